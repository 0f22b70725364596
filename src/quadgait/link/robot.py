"""What does the robot do every 8 ms? The real-time control loop behind the TCP link.

`Controller` owns the motion engine and a `Backend`. Its loop runs in its own thread at the
motion frame: at the start of each frame it applies the requests that arrived since the last
one (so a change takes effect at the next frame, and its reply names that frame), computes the
twelve targets, drives the backend, and hands a state snapshot to each telemetry subscriber
that is due. Nothing in the loop waits for a client: requests arrive through a queue, replies
and telemetry leave through callbacks that must not block (the server's queue them).

A gait change is validated off the loop (a few ms) and applied at the next frame with the old
step limits; its own step limits (tens of ms to compute) follow a few frames later, also
computed off the loop. So is a `list_gaits`: whether this robot can walk each gait it keeps
(`link.gaits`). Frame timing is measured: each frame's compute time, and an overrun
whenever a frame starts later than one frame after its deadline. In simulation a fall is
detected (the robot reports it and its physics stop stepping) and `reset` stands it back up.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadgait import calibration as calibration_module
from quadgait import measure
from quadgait.backend import Backend, BodyState
from quadgait.command import Command
from quadgait.engine import Engine
from quadgait.feasibility import StepLimits, step_limits
from quadgait.gait import Gait, GaitError
from quadgait.link import protocol
from quadgait.link.gaits import GaitShelf
from quadgait.odometry import Odometry
from quadgait.robots import Robot

log = logging.getLogger("quadgait.robot")

Reply = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class _LimitsReady:
    """The step limits of a gait, computed off the loop after the gait was switched to."""

    gait: Gait
    limits: StepLimits


@dataclass
class Subscriber:
    """A telemetry receiver: `send` must not block (the server queues and may drop)."""

    send: Reply
    rate: float
    next_due: float = 0.0


@dataclass
class FrameTiming:
    """Running figures of the control loop's timing."""

    frames: int = 0
    overruns: int = 0
    worst_compute: float = 0.0
    total_compute: float = 0.0
    recent: list[float] = field(default_factory=list)

    def add(self, compute: float, late: bool) -> None:
        self.frames += 1
        self.overruns += late
        self.total_compute += compute
        self.worst_compute = max(self.worst_compute, compute)
        self.recent.append(compute)
        if len(self.recent) > 1000:
            del self.recent[:500]

    def as_dict(self) -> dict[str, float]:
        mean = self.total_compute / self.frames if self.frames else 0.0
        return {
            "frames": self.frames,
            "overruns": self.overruns,
            "compute_mean_s": mean,
            "compute_max_s": self.worst_compute,
        }


class Controller:
    """The robot: motion engine + backend, run in real time, changed by protocol requests."""

    def __init__(
        self,
        robot: Robot,
        gait: Gait,
        backend: Backend,
        gait_store: Path | None = None,
        realtime: bool = True,
    ) -> None:
        self.robot = robot
        self.engine = Engine(robot, gait)
        self.backend = backend
        self.gaits = GaitShelf(robot, gait_store)
        self.realtime = realtime
        self.command = Command()
        # Dead reckoning of the applied walk command through the gait's calibration (paper §8):
        # x, y (m), yaw (rad) in the frame the robot started in.
        self.odometry = Odometry(self.gaits.calibration(gait.name))
        # The body's own velocity, measured as `quadgait walk` measures it (whole gait periods),
        # and the path it walked since the start or a reset.
        self.track = measure.BodyTrack()
        self.track.fit_to_period(gait.period)
        self.timing = FrameTiming()
        self.fallen = False
        self.state: BodyState | None = None
        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        self._subscribers: dict[int, Subscriber] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._refiner = ThreadPoolExecutor(max_workers=1, thread_name_prefix="step-limits")
        self.backend.start(self.engine.targets)
        self.state = self.backend.read()

    # -- the loop --------------------------------------------------------------------------------

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="control-loop", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._refiner.shutdown(wait=False, cancel_futures=True)
        self.backend.close()

    def submit(self, request: protocol.Request, reply: Reply, client: int = 0) -> None:
        """Queue a request for the next frame; `reply` gets the reply (it must not block).

        `client` identifies the connection, for its telemetry subscription.
        """
        self._requests.put((request, reply, client))

    def prepare(self, request: protocol.Request) -> protocol.Request:
        """Do a gait change's costly part (validation, step limits) outside the control loop.

        Safe from any thread; returns the request with the prepared change attached, so that
        the loop only switches to it. A change prepared against a gait that has changed since
        is prepared again in the loop. Raises `ProtocolError` for a gait the robot refuses.
        """
        if request.type == "set_calibration":
            try:
                parsed = calibration_module.parse(request.fields["calibration"])
            except calibration_module.CalibrationError as error:
                raise protocol.ProtocolError(
                    "invalid_calibration", str(error), error.field or "calibration"
                ) from None
            return protocol.Request(
                request.type, request.id, {**request.fields, "_calibration": parsed}
            )
        if request.type == "list_gaits":  # whether each can be walked: tens of ms a gait
            return protocol.Request(
                request.type, request.id, {**request.fields, "_listing": self.gaits.listing()}
            )
        if request.type not in ("set_gait", "load_gait"):
            return request
        base = self.engine.gait
        try:
            if request.type == "set_gait":
                wanted = base.replace(**request.fields["gait"])
            else:
                wanted = self.gaits.load(request.fields["name"])
                calibration = self.gaits.calibration(request.fields["name"])
            # Validate now (a few ms); the step limits follow from `_refine` a few frames later.
            prepared = self.engine.prepare_gait(wanted, provisional=self.engine.step_limits)
        except GaitError as error:
            raise protocol.gait_error(error) from None
        extra = {"_prepared": (base, prepared)}
        if request.type == "load_gait":
            extra["_calibration"] = calibration
        return protocol.Request(request.type, request.id, {**request.fields, **extra})

    def forget(self, client: int) -> None:
        """A client went away: stop its telemetry (safe from any thread)."""
        self._requests.put((None, None, client))

    def _run(self) -> None:
        frame = self.engine.frame
        deadline = time.monotonic()
        while not self._stop.is_set():
            started = time.monotonic()
            late = started > deadline + frame
            if late:
                deadline = started  # don't try to catch up a backlog of frames
            self.step_frame()
            self.timing.add(time.monotonic() - started, late)
            deadline += frame
            if self.realtime:
                pause = deadline - time.monotonic()
                if pause > 0:
                    time.sleep(pause)

    def step_frame(self) -> None:
        """One motion frame: requests, engine, backend, telemetry."""
        while True:
            try:
                request, reply, client = self._requests.get_nowait()
            except queue.Empty:
                break
            if request is None:
                self._subscribers.pop(client, None)
                continue
            if isinstance(request, _LimitsReady):
                if request.gait == self.engine.gait:
                    self.engine.update_step_limits(request.limits)
                continue
            try:
                self._handle(request, reply, client)
            except Exception:  # a failing reply callback must not stop the robot
                log.exception("could not answer %s", request.type)
        if not self.fallen:
            targets = self.engine.step(self.command)
            self.odometry.step(self.engine.command, self.engine.frame)
            self.backend.write(targets)
            self.backend.advance()
            self.state = self.backend.read()
            if self.state.torso is not None:
                self.track.add(self.engine.time, self.state.torso)
            if self.state.fallen:
                self.fallen = True
                log.warning("robot fell at frame %d; send reset", self.engine.frame_index)
        self._publish()

    # -- requests ----------------------------------------------------------------------------------

    def _handle(self, request: protocol.Request, reply: Reply, client: int) -> None:
        try:
            if request.type == "subscribe":
                result = self._on_subscribe(request, reply, client)
            else:
                result = getattr(self, f"_on_{request.type}")(request)
        except protocol.ProtocolError as error:
            error.request_id = request.id
            message = protocol.failure(error)
        except Exception as error:  # never let one request stop the robot
            log.exception("request %s failed", request.type)
            message = protocol.failure(
                protocol.ProtocolError("internal_error", f"{type(error).__name__}: {error}"),
                request.id,
            )
        else:
            # The frame that first uses the change (a state snapshot names its own frame).
            message = protocol.reply(request, **{"frame": self.engine.frame_index + 1, **result})
        reply(message)

    def _on_hello(self, request) -> dict[str, Any]:
        return {
            "version": protocol.VERSION,
            "robot": self.robot.name,
            "joint_names": list(self.robot.joint_names),
            "gait": self.engine.gait.model_dump(mode="json"),
            "limits": self.robot.gait_limits.model_dump(mode="json"),
            "frame_s": self.engine.frame,
        }

    def _on_set_gait(self, request) -> dict[str, Any]:
        if "_prepared" not in request.fields or request.fields["_prepared"][0] != self.engine.gait:
            request = self.prepare(request)
        return self._switch(request.fields["_prepared"][1])

    def _on_set_command(self, request) -> dict[str, Any]:
        fields = request.fields
        self.command = Command(fields["vx"], fields["vy"], fields["wz"])
        return {"command": [fields["vx"], fields["vy"], fields["wz"]]}

    def _switch(self, prepared) -> dict[str, Any]:
        """Apply a prepared gait now; compute its real step limits in the background."""
        self.engine.apply_gait(prepared)
        gait, arrays = prepared.gaits[0], prepared.arrays
        self.track.fit_to_period(gait.period)

        def refine() -> None:
            limits = step_limits(self.robot, arrays)
            self._requests.put((_LimitsReady(gait, limits), None, 0))

        self._refiner.submit(refine)
        return {"gait": gait.model_dump(mode="json")}

    def _on_get_state(self, request) -> dict[str, Any]:
        return {**self._snapshot(), "gait_parameters": self.engine.gait.model_dump(mode="json")}

    def _on_subscribe(self, request, reply: Reply, client: int) -> dict[str, Any]:
        rate = request.fields["rate"]
        if rate <= 0:
            self._subscribers.pop(client, None)
        else:
            self._subscribers[client] = Subscriber(reply, rate, time.monotonic())
        return {"rate": rate}

    def _on_stop(self, request) -> dict[str, Any]:
        self.command = Command()
        return {"command": [0.0, 0.0, 0.0]}

    def _on_reset(self, request) -> dict[str, Any]:
        try:
            self.backend.reset(self.engine.targets)
        except NotImplementedError as error:
            raise protocol.ProtocolError("not_supported", str(error)) from None
        self.fallen = False
        self.odometry.reset()
        self.track.clear()
        self.state = self.backend.read()
        return {"fallen": False}

    def _on_save_gait(self, request) -> dict[str, Any]:
        self.gaits.save(self.engine.gait, request.fields["name"], self.odometry.calibration)
        return {"saved": request.fields["name"]}

    def _on_load_gait(self, request) -> dict[str, Any]:
        if "_prepared" not in request.fields:
            request = self.prepare(request)
        result = self._switch(request.fields["_prepared"][1])
        # A gait's calibration travels with it: the one beside its file, else none.
        self.odometry.calibration = request.fields.get("_calibration") or self.gaits.calibration(
            request.fields["name"]
        )
        return result

    def _on_set_calibration(self, request) -> dict[str, Any]:
        if "_calibration" not in request.fields:
            request = self.prepare(request)
        self.odometry.calibration = request.fields["_calibration"]
        return {"calibration": self.odometry.calibration.model_dump(mode="json")}

    def _on_get_calibration(self, request) -> dict[str, Any]:
        return {"calibration": self.odometry.calibration.model_dump(mode="json")}

    def _on_list_gaits(self, request) -> dict[str, Any]:
        return request.fields.get("_listing") or self.gaits.listing()

    # -- telemetry -------------------------------------------------------------------------------

    def _snapshot(self) -> dict[str, Any]:
        engine, state = self.engine, self.state
        measured = self.track.velocity()
        data = {
            "frame": engine.frame_index,
            "time": engine.time,
            "phase": round(engine.clock, 6),
            "targets": _finite(engine.targets),
            "joints": _finite(state.joints) if state is not None else None,
            "torso": _finite(state.torso)
            if state is not None and state.torso is not None
            else None,
            "contacts": state.contacts.tolist() if state is not None else None,
            "joint_speeds": _finite(state.speeds)
            if state is not None and state.speeds is not None
            else None,
            "torques": _finite(state.torques)
            if state is not None and state.torques is not None
            else None,
            "command": [self.command.vx, self.command.vy, self.command.wz],
            "applied": _finite(engine.command),
            "odometry": _finite(self.odometry.pose),
            "calibrated": not self.odometry.calibration.is_identity,
            "walked": round(self.track.walked, 6)
            if state is not None and state.torso is not None
            else None,
            "measured": _finite(measured) if measured is not None else None,
            "clipped": engine.clipped,
            "scale": engine.scale,
            "fallen": self.fallen,
            "gait": engine.gait.name,
            "timing": self.timing.as_dict(),
        }
        return data

    def _publish(self) -> None:
        if not self._subscribers:
            return
        now = time.monotonic()
        due = [s for s in self._subscribers.values() if now >= s.next_due]
        if not due:
            return
        message = protocol.telemetry(**self._snapshot())
        for subscriber in due:
            subscriber.next_due = max(subscriber.next_due + 1.0 / subscriber.rate, now - 1.0)
            subscriber.send(message)


def _finite(values: np.ndarray) -> list[float]:
    """Numbers for JSON, rounded to 1 µm / 1 µrad. All are finite by construction."""
    return [round(float(value), 6) for value in np.asarray(values, dtype=float).ravel()]
