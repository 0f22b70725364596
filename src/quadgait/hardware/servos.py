"""How are a real robot's servos driven safely? `Servos`, and the `ServoBackend` over them.

A hardware module (pupper, dynamixel) offers its twelve servos as `Servos`: joint angles in
(rad, the robot file's order and signs; the module converts them to pulses or ticks through its
calibration file), measured angles out where the servos measure them, limp, and a watchdog on
the hardware side. `ServoBackend` makes a `quadgait.backend.Backend` of them, the one the
control loop drives, and adds what every real robot needs:

* **Safe start.** `start` connects, finds where the joints are (read from servos with
  feedback; without it, the robot's documented rest pose, the last key pose of its `lie`
  motion, in which the user places it), arms the hardware watchdog and plays the robot's
  `stand` motion and then a move to the gait's standing pose, every joint within its speed
  limit. The control loop, and so any walk command, starts only after that. Until the loop's
  first frame the backend holds the standing pose itself.
* **Safe stop.** `close` (the robot's Ctrl-C, SIGTERM) plays the `lie` motion from where the
  joints are, within the speed limits, and then goes limp (PWM pulses off, torque off).
* **The guard.** No target past a joint's range or speed limit is ever sent; a NaN keeps the
  joint's last target. The engine already keeps to those limits: the guard is the last line.
* **The watchdog.** When no frame reaches the servos for `WATCHDOG` s (the loop stalled), a
  thread in this process makes them limp and records why (`fault`); the hardware's own
  watchdog (`Servos.arm_watchdog`) does the same when the process dies or the link breaks.
  After a fault the servos stay limp until the robot is started again.
"""

from __future__ import annotations

import abc
import contextlib
import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from quadgait import motion as motion_module
from quadgait import scheduling
from quadgait.backend import Backend, BodyState
from quadgait.robots import Robot

log = logging.getLogger(__name__)

WATCHDOG = 0.1
"""s without a frame reaching the servos after which they go limp (issue 22: 100 ms)."""
HOLD_FRAMES = 2
"""Between the safe start and the loop's first frame, the held pose is sent again after this
many frame periods without a frame, so that the watchdog sees a living process."""
TAKE_OVER = 1.0
"""s from the `stand` motion's last key pose to the gait's standing pose (slower where a joint
would need it)."""


class HardwareError(ValueError):
    """A real robot cannot be driven as asked: a broken calibration file, a servo that does
    not answer, a pose out of range. `field` names the offending field (`joints.fl_knee.pin`)
    where there is one. (A ValueError: the `quadgait` command prints it, and exits 2.)"""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class Servos(abc.ABC):
    """Twelve servos as a hardware module drives them (angles in rad, the robot file's joint
    order and signs). Calls come from one thread at a time (`ServoBackend` holds a lock)."""

    feedback: bool = False
    """Whether `positions` measures the joints (bus servos do; hobby PWM servos don't)."""
    realtime: bool = True
    """Whether they may be driven from a thread at real-time priority. Not a library that
    busy-waits on its port for replies: at SCHED_FIFO it starves the kernel's threads that
    bring it the bytes it waits for (the Dynamixel SDK; docs/performance.md)."""

    @abc.abstractmethod
    def open(self) -> None:
        """Connect and configure; the servos stay limp until the first `send`."""

    @abc.abstractmethod
    def arm_watchdog(self, timeout: float) -> str:
        """Make the hardware side let the servos go limp when no `send` comes for `timeout`
        s (the process died, the link broke), or halt them where limp is not what the
        hardware can do (the Dynamixel X-series' Bus Watchdog holds the pose); says how."""

    @abc.abstractmethod
    def send(self, angles: np.ndarray) -> None:
        """Drive the twelve joints to these angles (12,), rad: already checked, finite and
        within the joints' ranges."""

    def positions(self) -> np.ndarray | None:
        """The joints' measured angles (12,), rad, or None without feedback."""
        return None

    def torques(self) -> np.ndarray | None:
        """The joints' torques (12,), N·m, where the servos measure a current; else None."""
        return None

    @abc.abstractmethod
    def limp(self) -> None:
        """Stop driving every joint (PWM pulses off; torque off)."""

    def close(self) -> None:  # noqa: B027 - optional: not every link holds a resource
        """Release the link (after `limp`)."""

    # -- what the servo calibration guide (`quadgait.hardware.servo_guide`) adjusts ----------

    def shift_zero(self, joint: int, radians: float) -> None:
        """Joint `joint` (0..11) to turn `radians` further along its positive direction at the
        same commanded angle: its zero in the calibration moves (seen at the next `send`)."""
        raise NotImplementedError(f"{type(self).__name__} cannot be calibrated by the guide")

    def flip_direction(self, joint: int, at: float) -> None:
        """Reverse joint `joint`'s direction, keeping the servo where it is for angle `at`."""
        raise NotImplementedError(f"{type(self).__name__} cannot be calibrated by the guide")

    def save_calibration(self, path: Path) -> Path:
        """Write the calibration as it is now, atomically; the path written."""
        raise NotImplementedError(f"{type(self).__name__} cannot be calibrated by the guide")

    def calibration_state(self) -> object:
        """The calibration as it is now, to give back to `restore_calibration` (a calibration
        given up puts the servos back as they were)."""
        raise NotImplementedError(f"{type(self).__name__} cannot be calibrated by the guide")

    def restore_calibration(self, state: object) -> None:
        """Use the calibration `calibration_state` returned (seen at the next `send`)."""
        raise NotImplementedError(f"{type(self).__name__} cannot be calibrated by the guide")


def rest_pose(robot: Robot) -> np.ndarray:
    """The pose a robot without position feedback must be placed in before it starts (12,),
    rad: the last key pose of its `lie` motion, which is also where the safe stop ends."""
    return _last_pose(robot, "lie")


def _last_pose(robot: Robot, name: str) -> np.ndarray:
    try:
        motion = motion_module.resolve(name, robot)
    except motion_module.MotionError as error:
        raise HardwareError(
            f"{robot.name} has no {name!r} motion for its safe start and stop: {error}"
        ) from None
    return motion_module.key_angles(motion, robot)[-1]


def start_motion(robot: Robot, standing: np.ndarray) -> motion_module.Motion:
    """The safe start's motion: the robot's `stand` motion (where it ships one), then
    `TAKE_OVER` s to `standing`, the gait's standing pose (12,), rad."""
    try:
        stand = motion_module.resolve("stand", robot)
        poses, then = stand.poses, stand.duration
    except motion_module.MotionError:
        poses, then = (), 0.0
    final = motion_module.KeyPose(
        time=then + TAKE_OVER,
        joints=dict(zip(robot.joint_names, np.asarray(standing, float).tolist(), strict=True)),
    )
    return motion_module.Motion(
        name="safe start",
        description="from the rest pose (or where the joints are) to the gait's standing pose",
        robot=robot.name,
        poses=(*poses, final),
    )


class ServoBackend(Backend):
    """A real robot's body for the control loop: `Servos` with a safe start, a safe stop, a
    guard on every target and a watchdog (this module's docstring)."""

    def __init__(
        self,
        robot: Robot,
        servos: Servos,
        watchdog: float = WATCHDOG,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.robot = robot
        self.servos = servos
        self.watchdog = float(watchdog)
        self.frame = float(robot.motion_frame)
        self._clock, self._sleep = clock, sleep  # (tests play the motions faster than real time)
        self._lower = robot.joint_array("lower").ravel()
        self._upper = robot.joint_array("upper").ravel()
        self._step = robot.joint_array("max_speed").ravel() * self.frame
        self._lock = threading.RLock()
        self._sent: np.ndarray | None = None  # the last targets sent
        self._fed = 0.0  # when they were sent (clock)
        self._holding = False  # between the safe start and the loop's first frame
        self._closed = threading.Event()
        self._guard_thread: threading.Thread | None = None
        self._fault: str | None = None  # why the servos went limp on their own (`fault`)
        self.hardware_watchdog = ""
        self.refused = 0  # targets the guard changed (NaN, out of range, too fast)

    @property
    def fault(self) -> str | None:
        """Why the servos went limp by themselves (the watchdog tripped), or None."""
        return self._fault

    # -- the loop's interface ----------------------------------------------------------------

    def start(self, targets: np.ndarray) -> None:
        standing = np.asarray(targets, dtype=float).reshape(12)
        if not np.all(np.isfinite(standing)):
            raise HardwareError("the standing pose has a non-finite angle; nothing was sent")
        where = self.begin()
        self._play(
            motion_module.MotionPlayer(self.robot, start_motion(self.robot, standing), where)
        )
        self.hold()  # until the control loop's first frame

    def begin(self, strict: bool = True) -> np.ndarray:
        """Connect, find where the joints are (12,), rad, check them, and arm the watchdogs;
        nothing is sent yet. `start` does this first; so does the servo calibration guide,
        not `strict`: its servos' readings go through a calibration not yet made, so a joint
        read outside its range is only reported (the guard then lets it move only inward)."""
        self.servos.open()
        if self.servos.feedback:
            where = self.servos.positions()
            if where is None or not np.all(np.isfinite(where)):
                raise HardwareError("the servos did not report where the joints are")
            source = "read from the servos"
        else:
            where, source = rest_pose(self.robot), "the rest pose (the lie motion's last pose)"
        outside = [
            f"{name} {np.degrees(value):.1f}° "
            f"(range {np.degrees(low):.0f}..{np.degrees(high):.0f}°)"
            for name, value, low, high in zip(
                self.robot.joint_names, where, self._lower, self._upper, strict=True
            )
            if not low - 1e-6 <= value <= high + 1e-6
        ]
        if outside and not strict:
            log.warning("joints read outside their ranges (uncalibrated): %s", ", ".join(outside))
        elif outside:
            raise HardwareError(
                "the joints are outside their ranges, so the robot will not start: "
                + ", ".join(outside)
                + "; move them by hand (servos limp) and start again",
                field="joints",
            )
        self.hardware_watchdog = self.servos.arm_watchdog(self.watchdog)
        log.info("hardware watchdog: %s", self.hardware_watchdog)
        log.info("starting from %s", source)
        self._sent = np.asarray(where, dtype=float).copy()
        self._guard_thread = threading.Thread(
            target=self._watch, name="servo-watchdog", daemon=True
        )
        self._holding = True
        self._guard_thread.start()
        return self._sent.copy()

    def move_to(self, pose: np.ndarray, seconds: float = TAKE_OVER) -> None:
        """Move from the last targets to `pose` (12,), rad, in `seconds` (minimum jerk; slower
        where a joint would pass its speed limit), then hold it."""
        self._holding = True
        pose = np.asarray(pose, dtype=float).reshape(12)
        motion = motion_module.Motion(
            name="move",
            robot=self.robot.name,
            poses=(
                motion_module.KeyPose(
                    time=seconds,
                    joints=dict(zip(self.robot.joint_names, pose.tolist(), strict=True)),
                ),
            ),
        )
        self._play(motion_module.MotionPlayer(self.robot, motion, self._sent))
        self.hold()

    def hold(self) -> None:
        """Keep sending the last targets until the next `write` (while a person looks, or
        until the control loop's first frame): the watchdog then sees a living process."""
        self._holding = True

    def resend(self) -> None:
        """Send the last targets again (after the servos' calibration changed)."""
        with self._lock:
            if self._fault is None and self._sent is not None:
                self._send(self._sent)

    @property
    def begun(self) -> bool:
        """Whether `begin` has connected the servos and sent (or held) a pose, and `close` has
        not yet released them."""
        return self._sent is not None and not self._closed.is_set()

    @property
    def targets(self) -> np.ndarray | None:
        """The last targets sent (12,), rad."""
        return None if self._sent is None else self._sent.copy()

    def write(self, targets: np.ndarray) -> None:
        with self._lock:
            self._holding = False
            if self._fault is None and not self._closed.is_set():
                self._send(self._guard(targets))

    def read(self) -> BodyState:
        with self._lock:
            measured = self.servos.positions() if self.servos.feedback else None
            torques = self.servos.torques() if self.servos.feedback else None
        if measured is None or not np.all(np.isfinite(measured)):
            measured = self._sent if self._sent is not None else np.zeros(12)
        return BodyState(joints=np.asarray(measured, dtype=float).copy(), torques=torques)

    def close(self) -> None:
        """The safe stop: lie down within the speed limits, then limp, then release."""
        if self._closed.is_set():
            return
        try:
            with self._lock:
                lie_down = self._fault is None and self._sent is not None
                self._holding = False
            if lie_down:
                log.info("safe stop: lying down, then going limp")
                lie = motion_module.resolve("lie", self.robot)
                self._play(motion_module.MotionPlayer(self.robot, lie, self._sent))
        finally:
            self._closed.set()
            with self._lock:
                self.servos.limp()
                self.servos.close()
            if self._guard_thread is not None:
                self._guard_thread.join(timeout=1.0)

    def recording_settings(self) -> dict:
        return {"source": type(self.servos).__name__, "hardware_watchdog": self.hardware_watchdog}

    # -- inside ------------------------------------------------------------------------------

    def _guard(self, targets: np.ndarray) -> np.ndarray:
        """`targets` as they may be sent: a non-finite one keeps its joint's last target, and
        each stays within its range and one frame's speed limit of the last sent. (A joint
        found outside its range, as an uncalibrated one may be, may only move back in.)"""
        wanted = np.asarray(targets, dtype=float).reshape(12)
        last = self._sent if self._sent is not None else np.clip(wanted, self._lower, self._upper)
        chosen = np.where(np.isfinite(wanted), wanted, last)
        low = np.maximum(last - self._step * 1.001, np.minimum(self._lower, last))
        high = np.minimum(last + self._step * 1.001, np.maximum(self._upper, last))
        guarded = np.clip(chosen, low, high)
        if not np.array_equal(guarded, wanted):
            self.refused += 1
            if self.refused == 1 or self.refused % 1000 == 0:
                bad = np.flatnonzero(guarded != wanted)
                names = ", ".join(self.robot.joint_names[i] for i in bad[:4])
                log.warning("servo guard changed %d target(s) (%s)", self.refused, names)
        return guarded

    def _send(self, angles: np.ndarray) -> None:
        try:
            self.servos.send(angles)
        except (HardwareError, OSError) as error:  # the link broke, or its watchdog fired
            self._trip(f"the servos refused a frame: {error}; they were made limp")
            return
        self._sent = angles.copy()
        self._fed = self._clock()

    def _trip(self, why: str) -> None:
        """Limp, and remember why (`fault`); nothing is sent after it. (Under the lock.)"""
        self._fault = f"{why}. Start the robot again."
        log.error(self._fault)
        with contextlib.suppress(HardwareError, OSError):
            self.servos.limp()

    def _play(self, player: motion_module.MotionPlayer) -> None:
        """Play a motion on the servos in real time, one frame per motion frame."""
        deadline = self._clock()
        frames = int(np.ceil(player.duration / self.frame)) + int(2.0 / self.frame)
        for _ in range(frames):
            with self._lock:
                if self._fault is not None:
                    return
                self._send(self._guard(player.step()))
            if player.done:
                return
            deadline += self.frame
            self._sleep(max(0.0, deadline - self._clock()))

    def _watch(self) -> None:
        """The in-process watchdog: limp when the loop stops sending frames. At real-time
        priority where allowed, as the loop (an ordinary thread preempted while it holds the
        interpreter's lock would hold up the loop too), unless the servos must not be driven
        so (`Servos.realtime`)."""
        if self.servos.realtime:
            scheduling.raise_priority("the servo watchdog")
        period = min(self.frame, self.watchdog / 4)
        while not self._closed.wait(period):
            with self._lock:
                if self._closed.is_set() or self._fault is not None:
                    return
                quiet = self._clock() - self._fed
                if self._holding and quiet >= HOLD_FRAMES * self.frame:
                    self._send(self._sent)  # the loop has not started yet: hold the pose
                elif not self._holding and quiet > self.watchdog:
                    self._trip(
                        f"no frame reached the servos for {quiet * 1000:.0f} ms (the watchdog's "
                        f"limit is {self.watchdog * 1000:.0f} ms): the control loop stalled; "
                        "the servos went limp"
                    )
                    return
