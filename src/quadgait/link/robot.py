"""What does the robot do every 8 ms? The real-time control loop behind the TCP link.

`Controller` owns the motion engine and a `Backend`. Its loop runs in its own thread at the
motion frame: each frame computes the twelve targets, drives the backend, and hands a state
snapshot to each telemetry subscriber that is due. Between frames the loop waits on its request
queue until the next frame's deadline, and handles each request the moment it arrives: a change
is committed then, the next frame uses it, and the reply goes at once, naming that frame and
how long it was until that frame was due (`frame`, `frame_starts_in_s`). Requests are only ever
handled in the loop's thread and never during a frame, so one thread alone touches the engine.
Nothing in the loop waits for a client: requests arrive through a queue, replies and telemetry
leave through callbacks that must not block (the server's queue them).

A gait change is validated off the loop (`prepare`, under a millisecond) and committed with the
step limits running then (provisional); its own step limits (45 ms to compute) follow once it
has run for `REFINE_AFTER` unchanged, computed off the loop. Each time the limits the engine
runs with change, the robot counts one more `step_limits_id`, and `get_step_limits` hands out
what they are (described off the loop too). A `list_gaits` is also computed off the loop:
whether this robot can walk each gait it keeps (`link.gaits`). Frame timing is measured: each
frame's compute time, how late it started after its deadline, and an overrun whenever a frame
starts later than one frame after its deadline.

Fixed motions (`play_motion`, `stop_motion`, `list_motions`) and getting up after a fall go
through the `quadgait.conductor.Conductor`, which decides each frame whether the walk or a
motion drives the joints: walking hands over after the stride under way, a motion hands back at
the gait's standing pose, and while a motion plays walk commands are refused (`motion_playing`).
A body that reports its torso pose (the simulation) gets up by itself after a fall, through the
physics; one that does not reports the fall, stops, and waits for a `reset` (which stays for
tests in simulation too: it puts the body back on its feet by hand).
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
from quadgait import measure, scheduling
from quadgait import motion as motion_module
from quadgait.backend import Backend, BodyState
from quadgait.command import DIRECTIONS, Command
from quadgait.conductor import Conductor, MotionBusyError, Phase
from quadgait.engine import Engine, PreparedGaits
from quadgait.feasibility import StepLimits, largest_command, step_limits
from quadgait.gait import Gait, GaitError
from quadgait.gait_arrays import GaitArrays
from quadgait.link import protocol
from quadgait.link.background import Background
from quadgait.link.gaits import GaitShelf
from quadgait.link.motions import MotionShelf, PreparedMotion
from quadgait.link.recording import RecordingShelf, RobotRecording
from quadgait.link.servo_calibration import ServoCalibration, ServoGuide, StepDone
from quadgait.odometry import Odometry
from quadgait.record import RecordingError
from quadgait.robots import LEG_NAMES, Robot

log = logging.getLogger("quadgait.robot")

Reply = Callable[[dict[str, Any]], None]

PREPARED = ("set_gait", "load_gait", "set_calibration", "list_gaits", "play_motion")
"""Requests with a costly part that `Controller.prepare` does off the loop; the others it
passes through unchanged."""


REFINE_AFTER = 0.016
"""s a new gait must have run before its own step limits are computed (45 ms of CPU): changes
that come faster (a slider dragged, a sweep) would each pay for limits nobody uses."""


@dataclass(frozen=True)
class _Change:
    """A gait change prepared off the loop: the gait it changes, and the engine's part."""

    base: Gait
    prepared: PreparedGaits


@dataclass(frozen=True)
class _LimitsReply:
    """The `get_step_limits` fields for the limits of gait switch number `switch`, computed
    off the loop; with `limits`: that gait's own limits, for the engine."""

    switch: int
    reply: dict[str, Any]
    limits: StepLimits | None = None


def step_limits_reply(arrays: GaitArrays, limits: StepLimits, final: bool) -> dict[str, Any]:
    """The fields of a `get_step_limits` reply but its id: limits running with one gait.

    `final`: whether they are that gait's own limits (False: a previous gait's, provisionally).
    About 0.2 ms: computed off the loop, with the limits.
    """
    length = limits.length[0]
    return {
        "gait": arrays.gaits[0].name,
        "final": final,
        "directions": limits.directions.tolist(),
        "length": {name: length[leg].tolist() for leg, name in enumerate(LEG_NAMES)},
        # The whole reachable stroke, which a turn on a larger share must keep within.
        "reach": None
        if limits.reach is None
        else {name: limits.reach[0][leg].tolist() for leg, name in enumerate(LEG_NAMES)},
        # No limit at all (no leg's stroke grows along that direction): null, not Infinity.
        "largest": {
            name: [value if np.isfinite(value) else None for value in command.tolist()]
            for name, command in (
                (name, largest_command(arrays, limits, name)[0]) for name in DIRECTIONS
            )
        },
    }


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
    worst_start_lag: float = 0.0
    total_start_lag: float = 0.0
    recent: list[float] = field(default_factory=list)

    def add(self, compute: float, late: bool, start_lag: float = 0.0) -> None:
        """One frame: its compute time (s), whether it overran, how late after its deadline it
        started (s)."""
        self.frames += 1
        self.overruns += late
        self.total_compute += compute
        self.worst_compute = max(self.worst_compute, compute)
        self.total_start_lag += start_lag
        self.worst_start_lag = max(self.worst_start_lag, start_lag)
        self.recent.append(compute)
        if len(self.recent) > 1000:
            del self.recent[:500]

    def as_dict(self) -> dict[str, float]:
        frames = max(self.frames, 1)
        return {
            "frames": self.frames,
            "overruns": self.overruns,
            "compute_mean_s": self.total_compute / frames,
            "compute_max_s": self.worst_compute,
            "start_lag_mean_s": self.total_start_lag / frames,
            "start_lag_max_s": self.worst_start_lag,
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
        recordings: Path | None = None,
        priority: bool = False,
        servo_guide: ServoGuide | None = None,
    ) -> None:
        self.robot = robot
        self.engine = Engine(robot, gait)
        self.backend = backend
        # The costly work off the loop, in a process of its own (`link.background`).
        self.background = Background()
        self.gaits = GaitShelf(robot, gait_store, run=self.background.run)
        self.motions = MotionShelf(robot)
        self.realtime = realtime
        self.priority = priority  # ask for real-time scheduling of the loop (`quadgait.scheduling`)
        # The walk and the fixed motions: which drives the joints each frame, and the command.
        self.conductor = Conductor(robot, self.engine)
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
        # Off the loop: each new gait's own step limits (45 ms, in `background`), and the
        # `get_step_limits` fields of the provisional ones it runs with until then (0.5 ms).
        self._refiner = ThreadPoolExecutor(1, "step-limits", initializer=scheduling.background)
        self._describer = ThreadPoolExecutor(
            1, "step-limits-reply", initializer=scheduling.background, initargs=(0,)
        )
        # When the loop waits between frames: the next frame's deadline (time.monotonic()).
        self._next_frame_at: float | None = None
        # The step limits the engine runs with: how many times they changed, and what they are
        # (None while being described: a `get_step_limits` then waits, a millisecond or so).
        self.step_limits_id = 0
        self._switches = 0  # gait switches: work for a superseded one is skipped
        self._limits_reply: dict[str, Any] | None = step_limits_reply(
            GaitArrays.of(robot, [gait]), self.engine.step_limits, final=True
        )
        self._limits_waiting: list[tuple[protocol.Request, Reply, int]] = []
        # A recording of the frames (`start_recording`), where clients' recordings go, and who
        # each client is (its hello's name: a recorded gait change says who made it).
        self.recording: RobotRecording | None = None
        self._get_up_recorded: tuple[str, int] | None = None  # the last get-up recorded
        self.recordings = RecordingShelf(recordings)
        self._client_names: dict[int, str] = {}
        self._client = 0  # the client whose request is being handled
        self._late = False  # whether the frame being run started late
        # A real robot's servo calibration (`calibrate_servos`): while active, its guide drives
        # the servos and the loop only reads them.
        self.servo_calibration = ServoCalibration(
            servo_guide, post=lambda done: self._requests.put((done, None, 0))
        )
        self.backend.start(self.engine.targets)
        self.state = self.backend.read()

    @property
    def command(self) -> Command:
        """The walk command (zero while a motion plays)."""
        return self.conductor.command

    @command.setter
    def command(self, command: Command) -> None:
        self.conductor.command = command

    # -- the loop --------------------------------------------------------------------------------

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="control-loop", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.servo_calibration.join(timeout=10.0)  # a calibration step's move ends first
        # The body first, the moment the loop has stopped: a real robot's safe stop must begin
        # before its watchdog finds no frame coming (`quadgait.hardware.servos`).
        self.backend.close()
        if self.recording is not None:
            self.stop_recording()
        self._refiner.shutdown(wait=False, cancel_futures=True)
        self._describer.shutdown(wait=False, cancel_futures=True)
        self.background.close()

    def submit(self, request: protocol.Request, reply: Reply, client: int = 0) -> None:
        """Queue a request for the loop, which handles it between frames, as soon as it can;
        `reply` gets the reply (it must not block).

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
        if request.type == "play_motion":  # parsed and solved for the robot: a few ms
            prepared_motion = self.motions.prepare(request.fields)
            return protocol.Request(
                request.type, request.id, {**request.fields, "_motion": prepared_motion}
            )
        if request.type == "list_gaits":  # whether each can be walked: tens of ms a gait
            return protocol.Request(
                request.type, request.id, {**request.fields, "_listing": self.gaits.listing()}
            )
        if request.type not in PREPARED:
            return request
        base, running = self.engine.gait, self.engine.step_limits
        try:
            if request.type == "set_gait":
                wanted = base.replace(self.engine.robot, **request.fields["gait"])
            else:
                wanted = self.gaits.load(request.fields["name"])
                calibration = self.gaits.calibration(request.fields["name"])
            # Validate now (under a ms); the gait's own step limits follow once it runs.
            prepared = self.engine.prepare_gait(wanted, provisional=running)
        except GaitError as error:
            raise protocol.gait_error(error) from None
        extra = {"_prepared": _Change(base, prepared)}
        if request.type == "load_gait":
            extra["_calibration"] = calibration
        return protocol.Request(request.type, request.id, {**request.fields, **extra})

    def forget(self, client: int) -> None:
        """A client went away: stop its telemetry (safe from any thread)."""
        self._requests.put((None, None, client))

    def _run(self) -> None:
        if self.priority:
            scheduling.raise_priority("the control loop")
        frame = self.engine.frame
        deadline = time.monotonic()
        while not self._stop.is_set():
            started = time.monotonic()
            late = started > deadline + frame
            lag = max(started - deadline, 0.0)
            if late:
                deadline = started  # don't try to catch up a backlog of frames
            self._late = late
            self.step_frame()
            self.timing.add(time.monotonic() - started, late, lag)
            deadline += frame
            if self.realtime:
                self._serve_until(deadline)

    def _serve_until(self, deadline: float) -> None:
        """Between frames: handle each request the moment it arrives, until `deadline`.

        Where the loop used to sleep. A request that arrives during a frame waits for its end.
        """
        self._next_frame_at = deadline
        try:
            while (pause := deadline - time.monotonic()) > 0:
                try:
                    item = self._requests.get(timeout=pause)
                except queue.Empty:
                    return
                self._take(*item)
        finally:
            self._next_frame_at = None

    def step_frame(self) -> None:
        """One motion frame: the requests still queued, then engine, backend, recording,
        telemetry."""
        started = time.monotonic()
        while True:
            try:
                item = self._requests.get_nowait()
            except queue.Empty:
                break
            self._take(*item)
        if self.servo_calibration.active:  # the guide drives the servos: only look
            self.state = self.backend.read()
        elif not self.fallen:
            falls = self.conductor.falls
            targets = self.conductor.step(self.state)
            if self.conductor.falls != falls:
                log.warning("robot fell at frame %d; getting up", self.engine.frame_index)
            self.odometry.step(self.engine.command, self.engine.frame)
            self.backend.write(targets)
            self.backend.advance()
            self.state = self.backend.read()
            if self.state.torso is not None:
                self.track.add(self.engine.time, self.state.torso)
            elif self.state.fallen:  # no pose to get up from: stop and wait for a reset
                self.fallen = True
                log.warning("robot fell at frame %d; send reset", self.engine.frame_index)
            if self.recording is not None:
                self._record_get_up()
                self.recording.frame(self, targets, time.monotonic() - started, self._late)
        self._publish()

    def _source(self) -> str:
        """Who made the change being handled, as a recording signs it (the client's name)."""
        return self._client_names.get(self._client, f"client {self._client}")

    def _record_get_up(self) -> None:
        """A get-up the robot began by itself (a fall), into the recording, once each try."""
        status = self.conductor.status()
        if status is None or status.phase is not Phase.GETTING_UP:
            return
        attempt = (status.name, status.attempts)
        if attempt != self._get_up_recorded:
            self._get_up_recorded = attempt
            self.recording.motion(self, "get_up", status.name, None, "robot")

    # -- recording ---------------------------------------------------------------------------------

    def start_recording(self, path: Path) -> dict[str, Any]:
        """Record every frame from the next one on to an MCAP file at `path` (see
        `link.recording`); raises `RecordingError` if it cannot be written or one runs."""
        if self.recording is not None:
            raise RecordingError(f"already recording to {self.recording.path}")
        self.recording = RobotRecording(path, self, self.backend.recording_settings())
        log.info("recording to %s", path)
        return self.recording.status()

    def stop_recording(self) -> dict[str, Any]:
        """Finish the recording; its summary (frames written and dropped, an error)."""
        if self.recording is None:
            raise RecordingError("not recording")
        recording, self.recording = self.recording, None
        summary = recording.close()
        log.info("recorded %d frames to %s", summary["frames"], summary["path"])
        return summary

    # -- requests ----------------------------------------------------------------------------------

    def _take(self, request, reply: Reply | None, client: int) -> None:
        """One item of the request queue, in the loop's thread, between frames."""
        if request is None:
            self._subscribers.pop(client, None)
            self._client_names.pop(client, None)
        elif isinstance(request, _LimitsReply):
            self._limits_described(request)
        elif isinstance(request, StepDone):
            self._servo_step_done(request)
        elif request.type == "get_step_limits" and self._limits_reply is None:
            self._limits_waiting.append((request, reply, client))
        else:
            self._answer(request, reply, client)

    def _answer(self, request: protocol.Request, reply: Reply, client: int) -> None:
        try:
            self._handle(request, reply, client)
        except Exception:  # a failing reply callback must not stop the robot
            log.exception("could not answer %s", request.type)

    def _handle(self, request: protocol.Request, reply: Reply, client: int) -> None:
        self._client = client
        if request.type == "hello":
            self._client_names[client] = request.fields.get("client") or f"client {client}"
        try:
            if request.type == "subscribe":
                result = self._on_subscribe(request, reply, client)
            elif request.type == "calibrate_servos":
                result = self._on_calibrate_servos(request, reply)
                if result is None:
                    return  # the step runs off the loop; its reply follows (`StepDone`)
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
            # The frame that first uses the change (a state snapshot names its own frame), and
            # how long until it is due: 0 when it starts now (in `step_frame`).
            starts_at = self._next_frame_at
            starts_in = max(starts_at - time.monotonic(), 0.0) if starts_at is not None else 0.0
            message = protocol.reply(
                request,
                **{"frame": self.engine.frame_index + 1, "frame_starts_in_s": starts_in, **result},
            )
        reply(message)

    def _on_hello(self, request) -> dict[str, Any]:
        return {
            "version": protocol.VERSION,
            "robot": self.robot.name,
            "joint_names": list(self.robot.joint_names),
            "gait": self.engine.gait.model_dump(mode="json"),
            "limits": self.robot.gait_limits.model_dump(mode="json"),
            "frame_s": self.engine.frame,
            "step_limits_id": self.step_limits_id,
            "servo_calibration": self.servo_calibration.available,
        }

    def _on_set_gait(self, request) -> dict[str, Any]:
        # A change is relative to the gait it was prepared against: against another, again.
        if (
            "_prepared" not in request.fields
            or request.fields["_prepared"].base != self.engine.gait
        ):
            request = self.prepare(request)
        return self._switch(request.fields["_prepared"])

    def _on_set_command(self, request) -> dict[str, Any]:
        fields = request.fields
        if self.servo_calibration.active and any(fields.values()):
            raise self._calibrating("walk")
        try:
            self.conductor.set_command(Command(fields["vx"], fields["vy"], fields["wz"]))
        except MotionBusyError as error:
            raise protocol.ProtocolError("motion_playing", str(error)) from None
        return {"command": [fields["vx"], fields["vy"], fields["wz"]]}

    def _switch(self, change: _Change) -> dict[str, Any]:
        """Commit a prepared gait for the next frame, with the step limits it was prepared with
        (provisional); describe them, then compute its own, off the loop."""
        prepared = change.prepared
        self.engine.apply_gait(prepared)
        gait, arrays = prepared.gaits[0], prepared.arrays
        if self.recording is not None:
            source = self._source()
            self.recording.gait(self, gait, source)
        self.track.fit_to_period(gait.period)
        self._switches += 1
        self.step_limits_id += 1
        self._limits_reply = None
        switch = self._switches

        def describe() -> None:
            if self._switches == switch:
                reply = step_limits_reply(arrays, prepared.limits, final=False)
                self._requests.put((_LimitsReply(switch, reply), None, 0))

        def refine() -> None:
            for wait in (0.0, REFINE_AFTER):
                time.sleep(wait)
                if self._switches != switch:
                    return  # another gait runs already: its own refinement is queued
            try:  # (45 ms in the background process: the loop's threads only wait)
                limits = self.background.run(step_limits, self.robot, arrays)
            except RuntimeError:  # stopping, or the background process broke
                if not self._stop.is_set():
                    log.exception("the new gait's own step limits could not be computed")
                return
            reply = step_limits_reply(arrays, limits, final=True)
            self._requests.put((_LimitsReply(switch, reply, limits), None, 0))

        self._describer.submit(describe)
        self._refiner.submit(refine)
        return {"gait": gait.model_dump(mode="json")}

    def _limits_described(self, described: _LimitsReply) -> None:
        """In the loop: a gait's own step limits are ready, or the provisional ones described."""
        if described.switch != self._switches:
            return  # for a gait that no longer runs
        if described.limits is not None:
            self.engine.update_step_limits(described.limits)
            self.step_limits_id += 1
        elif self._limits_reply is not None:
            return  # described after its own limits came: those stand
        self._limits_reply = described.reply
        waiting, self._limits_waiting = self._limits_waiting, []
        for item in waiting:
            self._answer(*item)

    def _on_get_step_limits(self, request) -> dict[str, Any]:
        return {"step_limits_id": self.step_limits_id, **self._limits_reply}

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
        self._stop_motion()  # never refused: a motion asked for stops too
        self.command = Command()
        return {"command": [0.0, 0.0, 0.0]}

    def _stop_motion(self) -> str | None:
        """Stop the motion asked for, if one plays, into the recording too: its name or None."""
        stopped = self.conductor.stop_motion()
        if stopped is not None and self.recording is not None:
            source = self._source()
            self.recording.motion(self, "stop", stopped, None, source)
        return stopped

    def _on_play_motion(self, request) -> dict[str, Any]:
        if "_motion" not in request.fields:
            request = self.prepare(request)
        prepared: PreparedMotion = request.fields["_motion"]
        if self.servo_calibration.active:
            raise self._calibrating("play a motion")
        try:
            self.conductor.play(prepared.motion, prepared.angles)
        except MotionBusyError as error:
            raise protocol.ProtocolError("motion_playing", str(error)) from None
        if self.recording is not None:
            source = self._source()
            content = prepared.motion.model_dump(mode="json", exclude_none=True)
            self.recording.motion(self, "play", prepared.motion.name, content, source)
        status = self.conductor.status()
        return {
            "motion": prepared.motion.name,
            "seconds": prepared.motion.duration,
            "phase": status.phase.value if status is not None else "playing",
        }

    def _on_stop_motion(self, request) -> dict[str, Any]:
        return {"stopped": self._stop_motion()}

    def _on_list_motions(self, request) -> dict[str, Any]:
        return self.motions.listing()

    # -- servo calibration (`link.servo_calibration`) ---------------------------------------------

    def _on_calibrate_servos(self, request, reply: Reply) -> dict[str, Any] | None:
        """`status` at once; a step off the loop (None: its reply follows)."""
        calibration = self.servo_calibration
        action = request.fields["action"]
        if action == "status":
            return calibration.status()
        if action == "start" and not calibration.active and calibration.available:
            if self.backend.fault is not None:
                raise protocol.ProtocolError("servos_limp", self.backend.fault, "action")
            if self.fallen or self.conductor.fallen:
                raise protocol.ProtocolError(
                    "calibrating", "the robot has fallen: stand it up before calibrating", "action"
                )
            self._stop_motion()
            self.command = Command()
        standing = motion_module.standing_pose(self.robot, self.engine.gait)
        calibration.begin(request, reply, standing)
        return None

    def _servo_step_done(self, done: StepDone) -> None:
        """In the loop: a calibration step ended; reply (the loop drives again after one
        that ended the calibration)."""
        result = self.servo_calibration.finished(done)
        if done.error is not None:
            done.error.request_id = done.request.id
            message = protocol.failure(done.error)
        else:
            message = protocol.reply(done.request, frame=self.engine.frame_index + 1, **result)
        try:
            done.reply(message)
        except Exception:  # a failing reply callback must not stop the robot
            log.exception("could not answer calibrate_servos")

    @staticmethod
    def _calibrating(what: str) -> protocol.ProtocolError:
        return protocol.ProtocolError(
            "calibrating",
            f"the servos are being calibrated, so the robot does not {what}: save or cancel "
            "the calibration first (the studio's Servos tab)",
        )

    def _on_reset(self, request) -> dict[str, Any]:
        if self.servo_calibration.active:
            raise self._calibrating("be reset")
        pose = self.conductor.reset()
        try:
            self.backend.reset(pose)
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
        result = self._switch(request.fields["_prepared"])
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

    def _on_start_recording(self, request) -> dict[str, Any]:
        try:
            path = self.recordings.path(request.fields.get("name"))
            return {"recording": self.start_recording(path)}
        except RecordingError as error:
            raise protocol.ProtocolError("recording_failed", str(error)) from None

    def _on_stop_recording(self, request) -> dict[str, Any]:
        try:
            return {"recording": self.stop_recording()}
        except RecordingError as error:
            raise protocol.ProtocolError("recording_failed", str(error)) from None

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
            "resting": round(engine.resting, 3),
            "targets": _finite(self.conductor.targets),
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
            "fallen": self.fallen or self.conductor.fallen,
            "motion": status.as_dict() if (status := self.conductor.status()) else None,
            "gait": engine.gait.name,
            "step_limits_id": self.step_limits_id,
            "recording": self.recording.status() if self.recording is not None else None,
            "timing": self.timing.as_dict(),
            "fault": self.backend.fault,
            "calibrating": self.servo_calibration.active,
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
