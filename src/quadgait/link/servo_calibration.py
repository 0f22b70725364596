"""How does a running robot calibrate its servos over the link? `ServoCalibration`.

A real robot (`quadgait robot --backend pupper|dynamixel`) is given its servo calibration
guide (`quadgait.hardware.servo_guide.Guide`, seen here only as a `ServoGuide`); the protocol's
`calibrate_servos` request runs one step of it (docs/protocol.md). While a calibration is
`active`, the control loop does not drive the servos: the guide does, holding the pose between
steps, and walk commands and motions are refused (`calibrating`). A step moves the servos for
up to a few seconds, so it runs in its own thread, one at a time (another step meanwhile is
refused, `servo_busy`); its reply is handed back to the loop (`post`), which sends it.
`save` and `cancel` end the calibration, the robot standing, and the loop drives again.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from quadgait.link import protocol

log = logging.getLogger("quadgait.robot")

ENDING = ("save", "cancel")
"""Steps after which, done, the calibration is over and the loop drives the servos again."""


class ServoGuide(Protocol):
    """What the robot needs of a servo calibration guide (`Guide` has it)."""

    def act(self, action: str, standing: np.ndarray, **fields: Any) -> dict[str, Any]: ...

    def report(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class StepDone:
    """A calibration step finished (off the loop): what to reply, for the loop to send."""

    request: protocol.Request
    reply: Callable[[dict[str, Any]], None]
    report: dict[str, Any] | None = None
    error: protocol.ProtocolError | None = None


class ServoCalibration:
    """The robot's servo calibration (this module's docstring). `guide` None: a robot
    without servos to calibrate (the simulation), which refuses every step."""

    def __init__(self, guide: ServoGuide | None, post: Callable[[StepDone], None]) -> None:
        self.guide = guide
        self._post = post
        self.active = False  # the guide, not the loop, drives the servos
        self._step: threading.Thread | None = None
        self._running = False  # a step is under way: from `begin` until its `finished`

    @property
    def available(self) -> bool:
        return self.guide is not None

    @property
    def busy(self) -> bool:
        return self._running

    def status(self) -> dict[str, Any]:
        guide = self._guide()
        return {"calibration": guide.report(), "calibrating": self.active, "busy": self.busy}

    def begin(self, request: protocol.Request, reply, standing: np.ndarray) -> None:
        """Start one step (`request`'s action) in its own thread; its reply is posted when the
        servos have moved. Raises `ProtocolError` for a step that cannot start now. (In the
        loop; the caller has checked that the robot may calibrate.)"""
        guide = self._guide()
        action = request.fields["action"]
        if self.busy:
            raise protocol.ProtocolError(
                "servo_busy",
                "the servos are still moving for the last calibration step: wait for its reply",
                "action",
            )
        if action != "start" and not self.active:
            raise protocol.ProtocolError(
                "not_calibrating",
                "no servo calibration is under way: start one first (action start)",
                "action",
            )
        fields = {key: value for key, value in request.fields.items() if key != "action"}
        self.active = True  # from now on the loop leaves the servos to the guide
        self._running = True
        self._step = threading.Thread(
            target=self._run,
            args=(guide, request, reply, standing.copy(), fields),
            name="servo-calibration",
            daemon=True,
        )
        self._step.start()

    def finished(self, done: StepDone) -> dict[str, Any] | None:
        """In the loop: a step ended; the calibration is over after a `start` that failed or
        an ending step that succeeded. The reply's result, or None for a refusal."""
        action = done.request.fields["action"]
        self._running = False
        if (done.error is not None and action == "start") or (
            done.error is None and action in ENDING
        ):
            self.active = False
        if done.error is not None:
            return None
        return {"calibration": done.report, "calibrating": self.active, "busy": False}

    def join(self, timeout: float) -> None:
        """Wait for a step under way (before the robot's safe stop drives the servos)."""
        if self._step is not None:
            self._step.join(timeout)

    def _guide(self) -> ServoGuide:
        if self.guide is None:
            raise protocol.ProtocolError(
                "not_supported",
                "this robot's servos need no calibration (a simulated robot): calibrate a real "
                "one, started with quadgait robot --backend pupper|dynamixel --servos FILE",
                "action",
            )
        return self.guide

    def _run(self, guide: ServoGuide, request, reply, standing: np.ndarray, fields) -> None:
        action = request.fields["action"]
        try:
            report = guide.act(action, standing, **fields)
        except ValueError as error:  # what the guide refuses (HardwareError names its field)
            refusal = protocol.ProtocolError(
                "servo_calibration", str(error), getattr(error, "field", None) or "action"
            )
            self._post(StepDone(request, reply, error=refusal))
        except Exception as error:  # a servo that broke off: say so, keep the robot
            log.exception("servo calibration step %s failed", action)
            refusal = protocol.ProtocolError(
                "servo_calibration", f"{type(error).__name__}: {error}", "action"
            )
            self._post(StepDone(request, reply, error=refusal))
        else:
            self._post(StepDone(request, reply, report=report))
