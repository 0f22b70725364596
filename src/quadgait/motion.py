"""What is a fixed motion, and which twelve joint targets does it give each motion frame?

The paper sorts a robot's motions into parametric ones (the walk) and fixed ones, "such as
shooting a ball and dancing". A fixed motion is a data file of key poses in time:

* each key pose is either the twelve joint angles by joint name (rad), or the four paws'
  positions in the body frame (m; origin at the middle of the four shoulders, x forward, y
  left, z up, not pitched), which the kinematics solves on each leg's walking knee branch;
* each has a `time` (s from the motion's start), strictly increasing; the first key pose's
  time is how long the motion takes to blend in from wherever the joints are;
* `interpolation` says how the joints move from one key pose to the next: `linear` (constant
  speed, corners at the key poses), `cubic` (a shape-preserving cubic through the key poses,
  smooth in speed, never overshooting a key pose: PCHIP, Fritsch & Carlson 1980, at rest at
  both ends) or `minimum_jerk` (Flash & Hogan 1985: 10s³ − 15s⁴ + 6s⁵ in each segment, at
  rest with zero acceleration at every key pose).

`parse` is the one validation layer (files, CLI, and later the link and the studio): a key
pose's joints must lie in the robot's ranges and its paws within reach; `MotionError` names the
key pose (index and time), the field and the range allowed.

Played through the engine's limits (`MotionPlayer`): the same servo limits as walking — each
target at most `max_speed` × frame from the last one, inside its joint's range, never NaN. A
motion whose path would need a joint faster than its recommended speed is *played slower*: each
segment that needs it is time-stretched until no joint exceeds its limit, and the plan says
which joint and by how much (`Plan.stretches`); it is never refused for speed. Interpolation
runs in joint space, so paw key poses are met exactly and the paws move on a smooth path
between them (not a straight line).

Handing back to walking: `standing_pose` is a gait's standing pose (each paw at its stroke
centre on the floor), `to_standing` the motion that goes there from anywhere; when it is done
`walking_engine` gives the gait's engine, its servo limits starting from there. `play` drives
any `Backend` frame by frame (the simulated robot, later the link's controller or a hardware
backend), and `MotionResult` measures what the body did.
"""

from __future__ import annotations

import enum
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from quadgait import kinematics, measure, stopping
from quadgait.backend import Backend, BodyState
from quadgait.engine import Engine
from quadgait.files import DataFileError, describe_validation_error, dump_yaml, read_yaml
from quadgait.files import write_atomically as _write_atomically
from quadgait.gait import Gait
from quadgait.posture import Posture, yaw_roll_pitch
from quadgait.robots import LEG_NAMES, Robot

MOTIONS_DIR = Path(__file__).parent / "motions"
"""The shipped motions: one folder per robot, `motions/<robot>/<name>.yaml`."""

Vector3 = tuple[float, float, float]

TIME_BOUND = 60.0
"""Longest a motion may last, s."""
PAW_BOUND = 1.0
"""Largest |coordinate| of a paw key pose in the body frame, m, for any robot."""


class Interpolation(enum.StrEnum):
    """How the joints move from one key pose to the next."""

    LINEAR = "linear"
    CUBIC = "cubic"
    MINIMUM_JERK = "minimum_jerk"


class MotionError(ValueError):
    """A motion is malformed, does not suit the robot, or cannot be found.

    `field` names the first offending field (`poses.2.joints.fl_knee`) where there is one,
    `pose` the index of its key pose.
    """

    def __init__(self, message: str, field: str | None = None, pose: int | None = None) -> None:
        super().__init__(message)
        self.field = field
        self.pose = pose


class KeyPose(BaseModel):
    """One key pose: its time, and either the twelve joint angles or the four paws."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    time: float = Field(description="seconds from the motion's start")
    joints: dict[str, float] | None = Field(None, description="joint name -> angle, rad")
    paws: dict[str, Vector3] | None = Field(
        None, description="leg (fl, fr, rl, rr) -> paw centre in the body frame, m"
    )

    @field_validator("time")
    @classmethod
    def _time_in_range(cls, value: float) -> float:
        if not 0 < value <= TIME_BOUND:  # also rejects NaN
            raise ValueError(f"{value:g} s is outside 0 (exclusive) to {TIME_BOUND:g} s")
        return value

    @field_validator("joints")
    @classmethod
    def _finite_angles(cls, value: dict[str, float] | None) -> dict[str, float] | None:
        for name, angle in (value or {}).items():
            if not np.isfinite(angle):
                raise ValueError(f"{name}: {angle} is not a finite angle")
        return value

    @field_validator("paws")
    @classmethod
    def _paws_of_four_legs(cls, value: dict[str, Vector3] | None) -> dict[str, Vector3] | None:
        if value is None:
            return value
        if sorted(value) != sorted(LEG_NAMES):
            raise ValueError(f"give all four legs {', '.join(LEG_NAMES)}; got {sorted(value)}")
        for leg, point in value.items():
            if not all(abs(coordinate) <= PAW_BOUND for coordinate in point):
                raise ValueError(f"{leg}: each coordinate must be within ±{PAW_BOUND:g} m")
        return value

    @model_validator(mode="after")
    def _joints_or_paws(self) -> KeyPose:
        if (self.joints is None) == (self.paws is None):
            raise ValueError("a key pose gives either `joints` or `paws`, exactly one of them")
        return self


class Motion(BaseModel):
    """A fixed motion: key poses in time for one robot, and how to move between them."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = "custom"
    description: str = ""
    robot: str = Field(description="the robot the key poses are for (its file's `name`)")
    interpolation: Interpolation = Interpolation.MINIMUM_JERK
    poses: tuple[KeyPose, ...] = Field(min_length=1, description="key poses, by time")

    @field_validator("interpolation", mode="before")
    @classmethod
    def _known_interpolation(cls, value: object) -> object:
        if isinstance(value, str) and value not in {kind.value for kind in Interpolation}:
            allowed = ", ".join(kind.value for kind in Interpolation)
            raise ValueError(f"unknown interpolation {value!r}; allowed: {allowed}")
        return value

    @property
    def duration(self) -> float:
        """The last key pose's time, s (before any stretching for speed)."""
        return self.poses[-1].time

    def to_yaml(self) -> str:
        data = self.model_dump(mode="json", exclude_none=True)
        return dump_yaml(data, header=f"quadgait motion: {self.name}")


# -- validation --------------------------------------------------------------------------------


def parse(data: dict[str, Any] | Motion, robot: Robot | None = None) -> Motion:
    """The one validation layer for motions: a mapping (file, CLI, protocol, studio) -> Motion.

    Checks the schema and that times strictly increase; with a robot, also that the motion is
    for it, every key pose names all twelve of its joints inside their ranges, and every paw is
    within reach (`key_angles`). Raises `MotionError` naming the key pose and the field.
    """
    if isinstance(data, Motion):
        motion = data
    else:
        if not isinstance(data, dict):
            raise MotionError(f"a motion is a mapping of fields, got {type(data).__name__}")
        try:
            motion = Motion.model_validate(data)
        except pydantic.ValidationError as error:
            location = error.errors()[0]["loc"]
            pose = location[1] if location[:1] == ("poses",) and len(location) > 1 else None
            raise MotionError(
                "invalid motion:\n" + describe_validation_error(error, "  "),
                ".".join(str(part) for part in location) or None,
                pose if isinstance(pose, int) else None,
            ) from None
    _check_times(motion)
    if robot is not None:
        key_angles(motion, robot)
    return motion


def _describe(motion: Motion, index: int) -> str:
    return f"key pose {index} (t = {motion.poses[index].time:g} s)"


def _check_times(motion: Motion) -> None:
    for index in range(1, len(motion.poses)):
        before, now = motion.poses[index - 1].time, motion.poses[index].time
        if not now > before:
            raise MotionError(
                f"motion {motion.name!r}: {_describe(motion, index)}: poses.{index}.time must "
                f"be later than key pose {index - 1}'s {before:g} s (times strictly increase)",
                f"poses.{index}.time",
                index,
            )


def key_angles(motion: Motion, robot: Robot) -> np.ndarray:
    """The key poses as joint angles (K, 12), rad, in the robot's joint order.

    Raises `MotionError` for a motion made for another robot, a joint name missing or unknown,
    a joint outside its range, or a paw out of reach or needing a joint outside its range.
    """
    if motion.robot != robot.name:
        raise MotionError(
            f"motion {motion.name!r} is for {motion.robot}, not {robot.name}", "robot"
        )
    legs = list(robot.legs.values())
    leg_set = kinematics.LegSet.of(legs)
    lower, upper = robot.joint_array("lower").ravel(), robot.joint_array("upper").ravel()
    names = robot.joint_names
    angles = np.empty((len(motion.poses), 12))
    for index, pose in enumerate(motion.poses):
        where = f"motion {motion.name!r}: {_describe(motion, index)}"
        if pose.joints is not None:
            unknown = sorted(set(pose.joints) - set(names))
            missing = [name for name in names if name not in pose.joints]
            if unknown:
                raise MotionError(
                    f"{where}: poses.{index}.joints.{unknown[0]}: {robot.name} has no joint "
                    f"{unknown[0]!r}; its joints are {', '.join(names)}",
                    f"poses.{index}.joints.{unknown[0]}",
                    index,
                )
            if missing:
                raise MotionError(
                    f"{where}: poses.{index}.joints: missing {', '.join(missing)} (a joint key "
                    "pose gives all twelve)",
                    f"poses.{index}.joints.{missing[0]}",
                    index,
                )
            angles[index] = [pose.joints[name] for name in names]
            for joint in range(12):
                value, low, high = angles[index, joint], lower[joint], upper[joint]
                if not low <= value <= high:
                    raise MotionError(
                        f"{where}: poses.{index}.joints.{names[joint]} = {value:.4f} rad "
                        f"({np.degrees(value):.1f}°) is outside the {robot.name} range "
                        f"{low:.4f} to {high:.4f} rad ({np.degrees(low):.1f} to "
                        f"{np.degrees(high):.1f}°)",
                        f"poses.{index}.joints.{names[joint]}",
                        index,
                    )
        else:
            paws = np.array([pose.paws[name] for name in robot.legs])  # (4, 3) body frame
            solved, reachable = kinematics.solve(leg_set, paw_in_leg_frames(robot, paws))
            inside = kinematics.within_limits(leg_set, solved)
            for leg_index, leg in enumerate(legs):
                if reachable[leg_index] and inside[leg_index]:
                    continue
                point = ", ".join(f"{value:.4f}" for value in paws[leg_index])
                if not reachable[leg_index]:
                    reason = "is out of reach of the leg"
                else:
                    joint = int(np.argmax(
                        (solved[leg_index] < leg.lower) | (solved[leg_index] > leg.upper)
                    ))  # fmt: skip
                    spec = leg.joints[joint]
                    reason = (
                        f"needs {spec.name} = {solved[leg_index, joint]:.4f} rad, outside its "
                        f"range {spec.lower:.4f} to {spec.upper:.4f} rad"
                    )
                raise MotionError(
                    f"{where}: poses.{index}.paws.{leg.name} = ({point}) m {reason}",
                    f"poses.{index}.paws.{leg.name}",
                    index,
                )
            angles[index] = solved.reshape(12)
    return angles


def paw_in_leg_frames(robot: Robot, paws: np.ndarray) -> np.ndarray:
    """Paw positions (..., 4, 3) in the body frame -> each leg's own frame (kinematics')."""
    shoulders = np.array([leg.shoulder for leg in robot.legs.values()])
    flip = np.array([[-1.0 if leg.mirror_x else 1.0, leg.side, 1.0] for leg in robot.legs.values()])
    return flip * (np.asarray(paws, dtype=float) - shoulders)


def paw_in_body_frame(robot: Robot, angles: np.ndarray) -> np.ndarray:
    """Joint angles (..., 12) -> the paws' positions (..., 4, 3) in the body frame, m."""
    legs = kinematics.LegSet.of(list(robot.legs.values()))
    in_legs = kinematics.forward(legs, np.asarray(angles, dtype=float).reshape(-1, 4, 3))
    shoulders = np.array([leg.shoulder for leg in robot.legs.values()])
    flip = np.array([[-1.0 if leg.mirror_x else 1.0, leg.side, 1.0] for leg in robot.legs.values()])
    return (in_legs * flip + shoulders).reshape((*np.shape(angles)[:-1], 4, 3))


# -- files ---------------------------------------------------------------------------------------


def load(path: str | os.PathLike[str], robot: Robot | None = None) -> Motion:
    """Read a motion file (YAML); with a robot, also check it suits that robot."""
    try:
        data = read_yaml(path)
    except DataFileError as error:
        raise MotionError(str(error)) from None
    try:
        return parse(data, robot)
    except MotionError as error:
        raise MotionError(f"{path}: {error}", error.field, error.pose) from None


def save(motion: Motion, path: str | os.PathLike[str]) -> None:
    """Write a motion file atomically: readers see the old file or the whole new one."""
    _write_atomically(path, motion.to_yaml())


def motion_files(robot: str) -> list[Path]:
    """The shipped motion files for a robot (by its name), by name."""
    return sorted((MOTIONS_DIR / robot).glob("*.yaml"))


def shipped(robot: str) -> list[str]:
    """The names of the motions shipped for a robot."""
    return [path.stem for path in motion_files(robot)]


def resolve(name_or_path: str | os.PathLike[str], robot: Robot) -> Motion:
    """A shipped motion's name (for this robot) or a motion file's path -> checked `Motion`."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or os.sep in text:
        return load(name_or_path, robot)
    path = MOTIONS_DIR / robot.name / f"{text}.yaml"
    if not path.exists():
        names = ", ".join(shipped(robot.name)) or "none"
        raise MotionError(
            f"unknown motion {text!r} for {robot.name}; shipped motions are {names} "
            "(or give the path of a .yaml file)"
        )
    return load(path, robot)


# -- interpolation -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Trajectory:
    """Joint angles through knots: `times` (K+1,) from 0, `angles` (K+1, J), and for the cubic
    the slopes (K+1, J) rad/s at the knots. Pure arrays: `at` and `speed` broadcast over t."""

    times: np.ndarray
    angles: np.ndarray
    interpolation: Interpolation
    slopes: np.ndarray | None = None

    @classmethod
    def through(
        cls, times: np.ndarray, angles: np.ndarray, interpolation: Interpolation
    ) -> Trajectory:
        times, angles = np.asarray(times, dtype=float), np.asarray(angles, dtype=float)
        slopes = None
        if interpolation is Interpolation.CUBIC:
            slopes = shape_preserving_slopes(times, angles)
        return cls(times, angles, Interpolation(interpolation), slopes)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def _segment(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each time's segment index, the segment's length h and where in it, s in [0, 1]."""
        t = np.clip(np.asarray(t, dtype=float), self.times[0], self.times[-1])
        index = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        length = self.times[index + 1] - self.times[index]
        return index, length, (t - self.times[index]) / length

    def at(self, t: np.ndarray | float) -> np.ndarray:
        """Joint angles (..., J) at times t (...), s; held at the ends outside [0, duration]."""
        index, length, s = self._segment(t)
        start, end = self.angles[index], self.angles[index + 1]
        s = s[..., None]
        if self.interpolation is Interpolation.LINEAR:
            return start + s * (end - start)
        if self.interpolation is Interpolation.MINIMUM_JERK:
            return start + minimum_jerk(s) * (end - start)
        h = length[..., None]
        h00, h10, h01, h11 = _hermite(s)
        return (
            h00 * start
            + h10 * h * self.slopes[index]
            + h01 * end
            + h11 * h * self.slopes[index + 1]
        )

    def speed(self, t: np.ndarray | float) -> np.ndarray:
        """Joint velocities (..., J), rad/s, at times t (inside [0, duration])."""
        index, length, s = self._segment(t)
        start, end = self.angles[index], self.angles[index + 1]
        s, h = s[..., None], length[..., None]
        if self.interpolation is Interpolation.LINEAR:
            return (end - start) / h
        if self.interpolation is Interpolation.MINIMUM_JERK:
            return minimum_jerk_rate(s) * (end - start) / h
        d00, d10, d01, d11 = (6 * s * s - 6 * s, 3 * s * s - 4 * s + 1, 6 * s - 6 * s * s,
                              3 * s * s - 2 * s)  # fmt: skip
        return (
            d00 * start / h
            + d10 * self.slopes[index]
            + d01 * end / h
            + d11 * self.slopes[index + 1]
        )

    def peak_speeds(self, samples: int = 201) -> np.ndarray:
        """(K, J) each segment's largest |joint speed|, rad/s (sampled densely)."""
        s = np.linspace(0.0, 1.0, samples)
        starts, lengths = self.times[:-1, None], np.diff(self.times)[:, None]
        t = starts + s[None, :] * lengths
        # Sampling at a segment's end would read the next segment: stay just inside it.
        t[:, -1] = self.times[1:] - 1e-9 * lengths[:, 0]
        return np.abs(self.speed(t)).max(axis=1)


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """The minimum-jerk profile 10s³ − 15s⁴ + 6s⁵ on [0, 1] (Flash & Hogan 1985): 0 to 1 with
    zero velocity and acceleration at both ends."""
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def minimum_jerk_rate(s: np.ndarray) -> np.ndarray:
    """d/ds of `minimum_jerk`: 30s² − 60s³ + 30s⁴ (its peak, at s = ½, is 15/8)."""
    return 30.0 * s * s * (1.0 - s) * (1.0 - s)


def _hermite(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cubic Hermite basis h00, h10, h01, h11 at s in [0, 1]."""
    s2, s3 = s * s, s * s * s
    return 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2


def shape_preserving_slopes(times: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Knot slopes (K+1, J) of the shape-preserving cubic (PCHIP, Fritsch & Carlson 1980).

    Zero at both ends (the motion starts and ends at rest) and where the angle turns back (a
    key pose that is a peak or a valley is passed at rest, so the path never overshoots it);
    elsewhere the weighted harmonic mean of the neighbouring secants, which keeps each segment
    monotone. The slopes are continuous at the knots by construction: the path is C¹.
    """
    lengths = np.diff(times)[:, None]  # (K, 1)
    secants = np.diff(angles, axis=0) / lengths  # (K, J)
    slopes = np.zeros_like(angles)
    if len(times) > 2:
        before, after = secants[:-1], secants[1:]
        h0, h1 = lengths[:-1], lengths[1:]
        w1, w2 = 2 * h1 + h0, h1 + 2 * h0
        same = (before * after) > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            mean = (w1 + w2) / (w1 / before + w2 / after)
        slopes[1:-1] = np.where(same, mean, 0.0)
    return slopes


# -- planning through the speed limits -----------------------------------------------------------


@dataclass(frozen=True)
class Stretch:
    """A segment played slower than the file says, because a joint would be too fast."""

    pose: int
    """The key pose the segment leads to (0: the blend-in from the start)."""
    joint: str
    """The joint that needed it most."""
    needed: float
    """The speed that joint would have needed, rad/s."""
    limit: float
    """Its recommended speed limit, rad/s."""
    planned: float
    """The segment's length in the file, s."""
    played: float
    """Its length as played, s."""

    @property
    def factor(self) -> float:
        return self.played / self.planned

    def describe(self) -> str:
        what = (
            "the blend-in to key pose 0" if self.pose == 0 else f"the move to key pose {self.pose}"
        )
        return (
            f"{what} is played {self.factor:.2f}× slower ({self.planned:.3f} s -> "
            f"{self.played:.3f} s): {self.joint} would need {self.needed:.2f} rad/s, its "
            f"limit is {self.limit:.2f} rad/s"
        )

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "factor": self.factor}


@dataclass(frozen=True)
class Plan:
    """How a motion is played from a start pose: the trajectory as played (times stretched
    where a joint would be too fast) and the stretches made."""

    motion: Motion
    trajectory: Trajectory
    stretches: tuple[Stretch, ...]

    @property
    def duration(self) -> float:
        return self.trajectory.duration


def plan(robot: Robot, motion: Motion, start: np.ndarray, angles: np.ndarray | None = None) -> Plan:
    """The motion's trajectory from the joints at `start` (12,), rad, through its key poses.

    The start is first brought inside the joint ranges. Every segment whose path needs a joint
    faster than its recommended `max_speed` is stretched in time until none does (for the
    cubic, whose slopes depend on the neighbouring segments too, repeatedly). `angles`: the
    key poses as `key_angles` gives them, where the caller has them.
    """
    lower, upper = robot.joint_array("lower").ravel(), robot.joint_array("upper").ravel()
    limit = robot.joint_array("max_speed").ravel()
    start = np.clip(np.nan_to_num(np.asarray(start, dtype=float).reshape(12)), lower, upper)
    keys = key_angles(motion, robot) if angles is None else angles
    knots = np.vstack((start[None], keys))
    planned = np.diff([0.0, *(pose.time for pose in motion.poses)])
    lengths = planned.copy()
    first_need: dict[int, tuple[int, float]] = {}
    for _ in range(60):
        trajectory = Trajectory.through(np.r_[0.0, np.cumsum(lengths)], knots, motion.interpolation)
        ratio = trajectory.peak_speeds() / limit  # (K, 12)
        worst = ratio.max(axis=1)
        if np.all(worst <= 1.0 + 1e-9):
            break
        for segment in np.flatnonzero(worst > 1.0 + 1e-9):
            joint = int(np.argmax(ratio[segment]))
            if segment not in first_need:
                first_need[int(segment)] = (joint, float(ratio[segment, joint] * limit[joint]))
        # A little over the ratio, so that the repeated cubic converges in a few rounds.
        lengths = lengths * np.where(worst > 1.0 + 1e-9, worst * 1.001, 1.0)
    else:  # pragma: no cover - the linear and minimum-jerk converge at once, the cubic soon
        lengths = lengths * float(ratio.max())
        trajectory = Trajectory.through(np.r_[0.0, np.cumsum(lengths)], knots, motion.interpolation)
    stretches = tuple(
        Stretch(
            pose=segment,
            joint=robot.joint_names[joint],
            needed=needed,
            limit=float(limit[joint]),
            planned=float(planned[segment]),
            played=float(lengths[segment]),
        )
        for segment, (joint, needed) in sorted(first_need.items())
    )
    return Plan(motion, trajectory, stretches)


class MotionPlayer:
    """One motion played frame by frame through the servo limits, from a start pose.

    `step` advances one motion frame and returns the twelve targets: the plan's pose at that
    time, then each target kept within `max_speed` × frame of the last and inside its range
    (a non-finite value becomes its window's edge), as the walking engine does. After the
    plan's end it holds the last key pose; `done` says when that is reached.
    """

    def __init__(
        self,
        robot: Robot,
        motion: Motion,
        start: np.ndarray,
        frame: float | None = None,
        angles: np.ndarray | None = None,
    ) -> None:
        self.robot = robot
        self.motion = motion
        self.frame = float(frame if frame is not None else robot.motion_frame)
        self.plan = plan(robot, motion, start, angles)
        self._lower = robot.joint_array("lower").ravel()
        self._upper = robot.joint_array("upper").ravel()
        self._speed_step = robot.joint_array("max_speed").ravel() * self.frame
        self.targets = self.plan.trajectory.angles[0].copy()
        self.time = 0.0
        self.frame_index = 0

    @property
    def duration(self) -> float:
        """How long the motion plays, s, stretches included."""
        return self.plan.duration

    @property
    def done(self) -> bool:
        """The motion's time is over and the targets are at its last key pose."""
        return self.time >= self.duration - 1e-9 and bool(
            np.allclose(self.targets, self.plan.trajectory.angles[-1], atol=1e-9)
        )

    @property
    def progress(self) -> float:
        """Share of the motion played, 0 to 1."""
        return min(1.0, self.time / self.duration)

    def step(self) -> np.ndarray:
        """Advance one motion frame; the twelve joint targets (12,), rad."""
        self.frame_index += 1
        self.time = self.frame_index * self.frame
        raw = self.plan.trajectory.at(min(self.time, self.duration))
        previous = self.targets
        low = np.maximum(previous - self._speed_step, self._lower)
        high = np.minimum(previous + self._speed_step, self._upper)
        self.targets = np.fmin(np.fmax(raw, low), high)
        return self.targets


# -- handing back to walking ---------------------------------------------------------------------


def standing_pose(robot: Robot, gait: Gait) -> np.ndarray:
    """The gait's standing pose (12,), rad: each paw at its stroke centre on the floor, at the
    gait's body heights FH, BH (its posture with a zero walk command, before any step)."""
    posture = Posture.of(
        robot,
        np.array([gait.front_height]),
        np.array([gait.back_height]),
        np.array([gait.front_foot]),
        np.array([gait.back_foot]),
    )
    legs = kinematics.LegSet.of(list(robot.legs.values()))
    angles, _ = kinematics.solve(legs, posture.leg_frame(posture.neutral))
    return np.clip(angles[0].reshape(12), legs.lower.ravel(), legs.upper.ravel())


def to_standing(robot: Robot, gait: Gait, seconds: float = 0.6) -> Motion:
    """The motion that goes from wherever the joints are to the gait's standing pose in
    `seconds` (minimum jerk; slower if a joint would need it): play it, and when it is done
    a new `quadgait.engine.Engine` for the gait takes over at that pose."""
    pose = standing_pose(robot, gait)
    return Motion(
        name=f"stand ({gait.name})",
        description=f"to {gait.name}'s standing pose, to hand back to walking",
        robot=robot.name,
        interpolation=Interpolation.MINIMUM_JERK,
        poses=(
            KeyPose(time=seconds, joints=dict(zip(robot.joint_names, pose.tolist(), strict=True))),
        ),
    )


def walking_engine(robot: Robot, gait: Gait, joints: np.ndarray) -> Engine:
    """The walking engine that takes over from a motion that ended at `joints` (12,), rad (the
    gait's standing pose, `to_standing`): its servo limits start from those targets, so its
    first frames move no joint faster than its limit, wherever the gait's clock starts."""
    engine = Engine(robot, gait)
    # `Engine.targets` is the engine's own last-targets row, where its rate limit starts.
    engine.targets[:] = np.clip(
        joints, robot.joint_array("lower").ravel(), robot.joint_array("upper").ravel()
    )
    return engine


GET_UPS: dict[str, str] = {
    "side": "get-up-from-side",
    "back": "get-up-from-back",
    "front": "get-up-from-front",
    "rear": "get-up-from-front",
}
"""How a robot lies -> the shipped motion that gets it up. The side get-up is made for a robot
on its right side (rolled about +90°, REP-103); on its left side `get_up` mirrors it. Nose down
and tail down, the body rests on its head or its rear end with the other end up; the front
get-up folds the legs so that it tips back onto its belly, then stands."""

_MIRRORED_LEG = {"fl": "fr", "fr": "fl", "rl": "rr", "rr": "rl"}


def mirror(motion: Motion, robot: Robot) -> Motion:
    """The motion mirrored left to right: each leg does what its partner across the body did.

    A joint key pose swaps the left and right legs' angles (each leg's frame has y outward, so
    the same angles mirror); a paw key pose swaps the legs and negates y.
    """
    names = robot.joint_names
    joints_of = {leg: names[index * 3 : index * 3 + 3] for index, leg in enumerate(robot.legs)}
    poses = []
    for pose in motion.poses:
        if pose.joints is not None:
            joints = {}
            for leg, partner in _MIRRORED_LEG.items():
                for mine, theirs in zip(joints_of[leg], joints_of[partner], strict=True):
                    if theirs in pose.joints:
                        joints[mine] = pose.joints[theirs]
            poses.append(KeyPose(time=pose.time, joints=joints))
        else:
            paws = {
                leg: (pose.paws[partner][0], -pose.paws[partner][1], pose.paws[partner][2])
                for leg, partner in _MIRRORED_LEG.items()
            }
            poses.append(KeyPose(time=pose.time, paws=paws))
    return motion.model_copy(update={"name": f"{motion.name} (mirrored)", "poses": tuple(poses)})


def get_up(robot: Robot, torso: np.ndarray) -> Motion | None:
    """The shipped get-up that fits how a torso pose (7) lies, mirrored for the left side; None
    if it is upright enough for `stand`."""
    how = lying(torso)
    if how is None:
        return None
    motion = resolve(GET_UPS[how], robot)
    # The body's left (y) axis points up when it lies on its right side, or on its back turned
    # towards the right: there the side get-up, and the back get-up that rolls it onto its right
    # side, fit as made; turned the other way, mirrored.
    _, _, left_up = _axes_up(torso)
    return mirror(motion, robot) if how in ("side", "back") and left_up < 0 else motion


BACK_TILT = 135.0
"""Degrees from upright past which a body lies on its back (rolled 110-130° it is nearer a side,
and the side get-up stands it: docs/performance.md)."""


def _axes_up(torso: np.ndarray) -> tuple[float, float, float]:
    """The world-z components of a torso pose's (7: x y z, w x y z) own z (up: the cosine of its
    tilt), x (forward) and y (left) axes."""
    w, x, y, z = (float(value) for value in np.asarray(torso, dtype=float)[3:7])
    return 1.0 - 2.0 * (x * x + y * y), 2.0 * (x * z - w * y), 2.0 * (y * z + w * x)


def lying(torso: np.ndarray) -> str | None:
    """How a torso pose (7: x y z, w x y z) lies: "back" (tilted past `BACK_TILT` from upright);
    past 45°, "front" or "rear" where the body's length axis is nearer the vertical than its
    width axis (nose down, or tail down), else "side"; None (upright enough to stand up with
    `stand`). A fall forward while walking leaves the ERS-210 on its head, pitched about 70°
    nose down, as often as on a side (`bench/bench_getup.py`)."""
    up, forward_up, left_up = _axes_up(torso)
    tilt = float(np.degrees(np.arccos(np.clip(up, -1.0, 1.0))))
    if tilt > BACK_TILT:
        return "back"
    if tilt > 45.0:
        if abs(forward_up) > abs(left_up):
            return "front" if forward_up < 0 else "rear"
        return "side"
    return None


# -- playing on a body ---------------------------------------------------------------------------


@dataclass
class Played:
    """What `play` saw: per motion frame after the start, the targets sent (T, 12) and the
    body's states (T), and the times (T,) s from the start."""

    times: np.ndarray
    targets: np.ndarray
    states: list[BodyState] = field(default_factory=list)


def play(
    backend: Backend,
    player: MotionPlayer,
    hold: float = 0.0,
    should_stop: Callable[[], bool] = stopping.requested,
    on_frame: Callable[[np.ndarray, BodyState], None] | None = None,
) -> Played:
    """Drive a backend through a motion frame by frame (write, advance, read), then hold its
    last pose for `hold` seconds. `should_stop` is asked every frame; when it says yes the
    motion is dropped and `stopping.Stopped` raised."""
    frames = int(np.ceil((player.duration + hold) / player.frame - 1e-9))
    targets, states = np.empty((frames, 12)), []
    for index in range(frames):
        if should_stop():
            raise stopping.Stopped(f"stopped at frame {index} of {frames}")
        targets[index] = player.step()
        backend.write(targets[index])
        backend.advance()
        state = backend.read()
        states.append(state)
        if on_frame is not None:
            on_frame(targets[index], state)
    times = (np.arange(frames) + 1) * player.frame
    return Played(times, targets, states)


UPRIGHT_TILT = np.radians(20.0)
"""Upright: roll and pitch both within this."""


@dataclass
class MotionResult:
    """What a played motion did, measured on the body (SI units; angles in rad).

    `standing`: at the end the robot is on its feet: not fallen by the walk's measure
    (`quadgait.measure.has_fallen` against the height it stands at in its gait's standing
    pose), rolled and pitched less than `UPRIGHT_TILT`, and every paw bearing load. `roll`,
    `pitch`, `height` (torso centre, m): at the end. `seconds`: how long the motion played
    (stretches included), `held` the time held after it. Peak joint speeds: of the targets
    sent (the engine's limit keeps them within `speed_limit`) and measured in the body (the
    last physics step of each frame).
    """

    motion: str
    standing: bool
    upright: bool
    roll: float
    pitch: float
    height: float
    standing_height: float
    paws_loaded: list[bool]
    seconds: float
    held: float
    stretches: list[dict[str, Any]]
    joints: list[str]
    target_peak_speed: list[float]
    measured_peak_speed: list[float]
    speed_limit: list[float]

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def measure_played(
    robot: Robot, player: MotionPlayer, played: Played, standing_height: float, start: np.ndarray
) -> MotionResult:
    """Measure a played motion on its body (see `MotionResult`); `start` the joints it began at."""
    last = played.states[-1]
    torso = last.torso if last.torso is not None else np.array([0, 0, standing_height, 1, 0, 0, 0])
    _, roll, pitch = yaw_roll_pitch(torso[3:7])
    upright = bool(abs(roll) < UPRIGHT_TILT and abs(pitch) < UPRIGHT_TILT)
    fallen = bool(measure.has_fallen(torso, standing_height))
    loaded = [bool(value) for value in last.contacts]
    sent = np.vstack((np.asarray(start, dtype=float)[None], played.targets))
    target_speed = np.abs(np.diff(sent, axis=0)).max(axis=0) / player.frame
    measured = [state.speeds for state in played.states if state.speeds is not None]
    measured_speed = np.abs(np.array(measured)).max(axis=0) if measured else np.zeros(12)
    return MotionResult(
        motion=player.motion.name,
        standing=bool(not fallen and upright and all(loaded)),
        upright=upright,
        roll=float(roll),
        pitch=float(pitch),
        height=float(torso[2]),
        standing_height=float(standing_height),
        paws_loaded=loaded,
        seconds=float(player.duration),
        held=max(0.0, float(played.times[-1] - player.duration)) if len(played.times) else 0.0,
        stretches=[stretch.as_dict() for stretch in player.plan.stretches],
        joints=list(robot.joint_names),
        target_peak_speed=target_speed.tolist(),
        measured_peak_speed=measured_speed.tolist(),
        speed_limit=robot.joint_array("max_speed").ravel().tolist(),
    )
