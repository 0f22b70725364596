"""What did the body do? The one measurement of a walking robot, from what its body reports.

Every figure is measured on the body (the simulated torso, or a real robot's pose where it is
known), never computed from the command. `quadgait walk`, the tuner, the robot link and the
studio all measure through this module:

* vx, vy (m/s) and wz (rad/s): the torso's mean velocity in its own heading frame — each
  frame's displacement turned into the heading halfway through the frame, summed, over the time
  (`body_velocity`); `BodyTrack` applies it to the last seconds of a live robot;
* distance (m), heading drift (rad, measured yaw change less the commanded one);
* roll and pitch (rad, RMS and largest magnitude), and whether the robot fell (`has_fallen`);
* foot slip: mean horizontal speed of paws bearing load — their touch reading over 5% of the
  robot's weight (m/s); sinking: how deep loaded paws press into the floor (m);
* swing contact: the share of swing time during which the paw touches the floor (a touch over
  1% of the robot's weight);
* joint speeds (99th percentile of |q̇|, rad/s) and the torque at the joints (99th percentile
  of |τ|, N·m), each against its limit, and the share of samples with a joint past its no-load
  speed or its stall torque. Samples are taken at every physics step (a search would otherwise
  find what happens between samples); each holds the speed at the step's end and the torque
  applied through the step.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from quadgait.posture import yaw_roll_pitch
from quadgait.robots import Robot

FELL_HEIGHT = 0.4
"""Fallen: torso centre below this fraction of the height the robot stood at."""
FELL_TILT = np.radians(60.0)
"""Fallen: roll or pitch beyond this."""
GRAVITY = 9.81


def has_fallen(torso: np.ndarray, height: float | np.ndarray) -> np.ndarray:
    """Whether torso poses (..., 7) lie fallen: below FELL_HEIGHT × `height` (the standing
    torso's height, m), or rolled or pitched past FELL_TILT."""
    _, roll, pitch = yaw_roll_pitch(torso[..., 3:7])
    return (
        (torso[..., 2] < FELL_HEIGHT * height)
        | (np.abs(roll) > FELL_TILT)
        | (np.abs(pitch) > FELL_TILT)
    )


def contact_threshold(robot: Robot) -> float:
    """A paw touches the floor when its touch reading exceeds 1% of the robot's weight, N
    (the swing-contact measure: above the contact solver's noise, far below any push)."""
    return 0.01 * robot.total_mass * GRAVITY


SWING_LOAD = 0.20
"""A swing paw that carries more than this share of the robot's weight is standing on the
floor, not brushing it (the swing-load share: what a paw that lands early or drags does)."""


def swing_load_threshold(robot: Robot) -> float:
    """N: `SWING_LOAD` of the robot's weight."""
    return SWING_LOAD * robot.total_mass * GRAVITY


def load_threshold(robot: Robot) -> float:
    """A paw bears load when its touch reading exceeds 5% of the robot's weight, N."""
    return 0.05 * robot.total_mass * GRAVITY


def body_velocity(torso: np.ndarray, time: np.ndarray) -> tuple[float, float, float]:
    """(vx, vy, wz): the mean velocity of torso poses (T, 7) taken at `time` (T,), s, in the
    body's own heading frame (m/s forward and left, rad/s counter-clockwise): each interval's
    displacement turned into the body's heading halfway through it, summed, over the time."""
    yaw = np.unwrap(yaw_roll_pitch(torso[:, 3:7])[0])
    moves = np.diff(torso[:, :2], axis=0)  # world-frame displacement per interval
    # An arc's chord points along the heading halfway through it: turned into the mid heading,
    # a turning walk keeps its sideways speed however coarse the samples (telemetry: 20 Hz).
    heading = 0.5 * (yaw[:-1] + yaw[1:])
    cos, sin = np.cos(heading), np.sin(heading)
    duration = float(time[-1] - time[0]) if len(time) > 1 else 0.0
    if duration <= 0:
        return 0.0, 0.0, 0.0
    forward = cos * moves[:, 0] + sin * moves[:, 1]
    left = -sin * moves[:, 0] + cos * moves[:, 1]
    return (
        float(forward.sum() / duration),
        float(left.sum() / duration),
        float((yaw[-1] - yaw[0]) / duration),
    )


def servo_use(speeds: np.ndarray, torques: np.ndarray, robot: Robot) -> tuple[float, float]:
    """The worst joint's speed as a percentage of its speed limit, and its torque at the joint
    as a percentage of its stall torque."""
    speed_use = np.abs(speeds) / robot.joint_array("max_speed").ravel()
    torque_use = np.abs(torques) / robot.joint_array("max_torque").ravel()
    return float(100 * speed_use.max()), float(100 * torque_use.max())


@dataclass
class WalkResult:
    """What one run measured on the robot's body (SI units; angles in rad)."""

    vx: float
    vy: float
    wz: float
    distance: float
    heading_drift: float
    roll_rms: float
    roll_max: float
    pitch_rms: float
    pitch_max: float
    fell: bool
    fell_at: float | None
    slip: float
    sinking: float
    joint_speed_p99: list[float]
    joint_speed_limit: list[float]
    joint_speed_over_limit: float
    torque_p99: list[float]
    torque_limit: list[float]
    swing_contact: float
    swing_load: float
    over_no_load_speed: float
    over_stall_torque: float
    commanded: list[float]
    applied: list[float]
    seconds: float
    settle: float
    timestep: float
    floor_friction: float

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class Trace:
    """What one run logged: per frame (T = frames + 1) the torso pose (T, 7), the paws' lowest
    points (T, 4, 3, m) and whether each bears load (T, 4); per physics step after settling the
    joint speeds and torques (S, 12); the swing-contact share and the swing-load share (of
    swing samples whose paw carries more than `SWING_LOAD` of the robot's weight);
    `settle_frames` frames of settling come first."""

    torso: np.ndarray
    paws: np.ndarray
    loaded: np.ndarray
    joint_speeds: np.ndarray
    torques: np.ndarray
    swing_contact: float
    settle_frames: int
    swing_load: float = 0.0


@dataclass
class Conditions:
    """What a run was asked and ran with: the commanded and applied (after step-limit scaling)
    walk commands, the standing height (m), the robot's joint limits (12,) — speed limit,
    no-load speed (rad/s) and stall torque (N·m) — durations (s) and the physics settings."""

    commanded: np.ndarray
    applied: np.ndarray
    height: float
    speed_limits: np.ndarray
    no_load_speeds: np.ndarray
    torque_limits: np.ndarray
    frame: float
    seconds: float
    settle: float
    timestep: float
    floor_friction: float


def summarise(trace: Trace, run: Conditions) -> WalkResult:
    """Measure one run (see the module's docstring for each figure)."""
    torso, settled = trace.torso, trace.settle_frames
    fallen = has_fallen(torso, run.height)
    after = torso[settled:]
    _, roll, pitch = yaw_roll_pitch(after[:, 3:7])
    duration = (len(after) - 1) * run.frame
    vx, vy, wz = body_velocity(after, np.arange(len(after)) * run.frame)
    # Slip: horizontal speed of paws bearing load at both ends of a frame.
    paws, loaded = trace.paws[settled:], trace.loaded[settled:]
    paw_moves = np.linalg.norm(np.diff(paws[:, :, :2], axis=0), axis=-1) / run.frame
    touching = loaded[:-1] & loaded[1:]
    slip = float(paw_moves[touching].mean()) if touching.any() else 0.0
    # Sinking: how deep loaded paws press into the floor (the soft contact's penetration).
    below = -paws[1:, :, 2][loaded[1:]]
    sinking = float(np.mean(below)) if below.size else 0.0
    joint_speed, torque = np.abs(trace.joint_speeds), np.abs(trace.torques)
    speeds = np.percentile(joint_speed, 99, axis=0)
    torques = np.percentile(torque, 99, axis=0)
    return WalkResult(
        vx=vx,
        vy=vy,
        wz=wz,
        distance=float(np.linalg.norm(after[-1, :2] - after[0, :2])),
        heading_drift=float(wz * duration - run.applied[2] * duration),
        roll_rms=float(np.sqrt(np.mean(roll**2))),
        roll_max=float(np.abs(roll).max()),
        pitch_rms=float(np.sqrt(np.mean(pitch**2))),
        pitch_max=float(np.abs(pitch).max()),
        fell=bool(fallen.any()),
        fell_at=float(np.argmax(fallen) * run.frame) if fallen.any() else None,
        slip=slip,
        sinking=round(sinking, 6),
        joint_speed_p99=speeds.round(4).tolist(),
        joint_speed_limit=run.speed_limits.tolist(),
        joint_speed_over_limit=float(np.max(speeds / run.speed_limits)),
        torque_p99=torques.round(4).tolist(),
        torque_limit=run.torque_limits.tolist(),
        swing_contact=round(trace.swing_contact, 5),
        swing_load=round(trace.swing_load, 5),
        over_no_load_speed=float(np.mean(np.any(joint_speed > run.no_load_speeds, axis=1))),
        over_stall_torque=float(np.mean(np.any(torque > run.torque_limits * (1 + 1e-6), axis=1))),
        commanded=np.asarray(run.commanded, dtype=float).tolist(),
        applied=np.asarray(run.applied).round(5).tolist(),
        seconds=run.seconds,
        settle=run.settle,
        timestep=run.timestep,
        floor_friction=run.floor_friction,
    )


_WORST_IS_LARGEST = (
    "roll_rms",
    "roll_max",
    "pitch_rms",
    "pitch_max",
    "slip",
    "sinking",
    "joint_speed_over_limit",
    "swing_contact",
    "swing_load",
    "over_no_load_speed",
    "over_stall_torque",
)


def worst(results: Sequence[WalkResult], command: Sequence[float]) -> WalkResult:
    """One result holding the worst value of each key over several runs of one command.

    Speeds: the least progress in the commanded direction (for a zero command, the largest
    drift); fell: any; angles, slip, joint speeds and torques: the largest.
    """
    command = np.asarray(command, dtype=float)
    picked = dict(results[0].as_dict())
    for index, key in enumerate(("vx", "vy", "wz")):
        values = np.array([getattr(result, key) for result in results])
        sign = np.sign(command[index])
        if sign == 0:
            picked[key] = float(values[np.argmax(np.abs(values))])
        else:
            picked[key] = float(values[np.argmin(values * sign)])
    for key in _WORST_IS_LARGEST:
        picked[key] = max(getattr(result, key) for result in results)
    picked["distance"] = min(result.distance for result in results)
    picked["heading_drift"] = max((r.heading_drift for r in results), key=abs)
    picked["fell"] = any(result.fell for result in results)
    falls = [result.fell_at for result in results if result.fell_at is not None]
    picked["fell_at"] = min(falls) if falls else None
    for key in ("joint_speed_p99", "torque_p99"):
        picked[key] = np.max([getattr(result, key) for result in results], axis=0).tolist()
    picked["timestep"] = min(result.timestep for result in results)
    picked["floor_friction"] = min(result.floor_friction for result in results)
    return WalkResult(**picked)


class BodyTrack:
    """A live robot's last seconds of torso poses, measured as `quadgait walk` measures a run.

    `add` takes a pose and its time (each motion frame on the robot, each telemetry message in
    the studio); `velocity` is `body_velocity` over the last `window` seconds, which
    `fit_to_period` sets to whole gait periods so that the stride's sway cancels. `walked` is
    the path the body travelled since the track began (m), its position taken once a gait
    period, so that the sway does not add to it. A clock that starts again (the robot was reset
    or restarted) empties the window; `clear` starts the path again too.
    """

    def __init__(self, window: float = 1.0) -> None:
        self.window = window
        self.period = window
        self._times: deque[float] = deque()
        self._poses: deque[np.ndarray] = deque()
        self.walked = 0.0
        self._walked_from: tuple[float, np.ndarray] | None = None

    def fit_to_period(self, period: float, least: float = 0.8) -> None:
        """Whole gait periods, at least `least` s."""
        self.period = period
        self.window = period * max(1, int(np.ceil(least / period - 1e-9)))

    def clear(self) -> None:
        self._times.clear()
        self._poses.clear()
        self.walked, self._walked_from = 0.0, None

    def _walk(self, time: float, xy: np.ndarray) -> None:
        if self._walked_from is None or time < self._walked_from[0]:
            self._walked_from = (time, xy)
        elif time - self._walked_from[0] >= self.period - 1e-9:
            self.walked += float(np.hypot(*(xy - self._walked_from[1])))
            self._walked_from = (time, xy)

    def add(self, time: float, torso: np.ndarray) -> bool:
        """Take the pose at `time` (s); False if no time passed since the last (ignored)."""
        if self._times and time == self._times[-1]:
            return False  # no frame ran since (a fallen robot stops its clock)
        if self._times and time < self._times[-1]:
            self.clear()
        self._times.append(float(time))
        self._poses.append(np.array(torso, dtype=float))
        self._walk(float(time), self._poses[-1][:2])
        while self._times[0] < time - self.window - 1e-9:
            self._times.popleft()
            self._poses.popleft()
        return True

    def velocity(self) -> tuple[float, float, float] | None:
        """(vx, vy, wz) over the window; None until half a window has been seen."""
        if len(self._times) < 2 or self._times[-1] - self._times[0] < 0.5 * self.window:
            return None
        return body_velocity(np.array(self._poses), np.array(self._times))
