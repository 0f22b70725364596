"""How does a walk command become each leg's stroke, and how large may a step be? (paper §6)

A walk command (vx, vy, wz) — m/s forward, m/s left, rad/s counter-clockwise, as a ROS Twist —
becomes for each leg a *stroke vector*: how far the paw travels relative to the ground frame of
the body during one stance, pointing the way the body moves. It is the vector sum of three parts
(the paper's Fig. 6): forward (vx, 0), sideways (0, vy), and turning, tangent to the circle about
the body centre through the leg's stroke centre: wz × r = (−wz r_y, wz r_x). Each part is a
velocity; times the stance time β·T it is a length. So a commanded speed means something:

    stroke vector = (v + wz × r) · β · T

The paper's own signs (forward, right sideways and right turn positive) map to (vx, −vy, −wz).

Each leg's maximum step (the paper's Fig. 7) is computed, not drawn: for each direction of travel,
the longest stroke for which every sampled point of the leg's whole stroke (stance and swing,
with the gait's shape and lift) is reachable, inside the joint ranges, and moves no joint faster
than its speed limit. A command whose strokes exceed a limit is scaled down as a whole, keeping
its direction; the scale factor tells the caller by how much.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadgait import kinematics, stroke
from quadgait.gait import Gait, StepLimit
from quadgait.posture import Posture
from quadgait.robots import LEG_NAMES, Robot

COMMAND_BOUNDS = {"vx": 10.0, "vy": 10.0, "wz": 50.0}
"""Largest magnitude accepted for each command field (m/s, m/s, rad/s): a sanity bound only;
the step limits decide what a robot can really do."""


class CommandError(ValueError):
    """A walk command field is not a finite number within its bound."""


@dataclass(frozen=True)
class Command:
    """A walk command: vx, vy in m/s (forward, left), wz in rad/s (counter-clockwise)."""

    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0

    def __post_init__(self) -> None:
        for field, bound in COMMAND_BOUNDS.items():
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise CommandError(f"{field} must be a number, got {value!r}")
            if not math.isfinite(value) or abs(value) > bound:
                raise CommandError(f"{field} = {value!r} is outside -{bound:g} to {bound:g}")

    @classmethod
    def from_paper(cls, forward: float, right: float, turn_right: float) -> Command:
        """The paper's convention: forward, right sideways and right turn positive (§6)."""
        return cls(forward, -right, -turn_right)

    def as_array(self) -> np.ndarray:
        return np.array([self.vx, self.vy, self.wz])


def stroke_parts(command: np.ndarray, centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """The three parts of each leg's stroke vector (Fig. 6): (..., 3 parts, 4 legs, 2) m.

    command (..., 3), centres (..., 4, ≥2) stroke centres in the level frame (m), stance_time
    (...) s. Part 0 is forward, 1 sideways, 2 turning.
    """
    command = np.asarray(command, dtype=float)
    t = np.asarray(stance_time, dtype=float)[..., None]
    vx, vy, wz = (command[..., i : i + 1] * t for i in range(3))  # (..., 1) each
    zeros = np.zeros_like(centres[..., 0])
    forward = np.stack((vx + zeros, zeros), axis=-1)
    sideways = np.stack((zeros, vy + zeros), axis=-1)
    turning = np.stack((-wz * centres[..., 1], wz * centres[..., 0]), axis=-1)
    return np.stack((forward, sideways, turning), axis=-3)


def stroke_vectors(command: np.ndarray, centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """Each leg's stroke vector (..., 4, 2) m: (v + wz × r) · stance time, the parts' sum."""
    command = np.asarray(command, dtype=float)
    t = np.asarray(stance_time, dtype=float)[..., None]
    vx, vy, wz = command[..., 0:1], command[..., 1:2], command[..., 2:3]
    x = (vx - wz * centres[..., 1]) * t
    y = (vy + wz * centres[..., 0]) * t
    return np.stack((x, y), axis=-1)


def body_velocity(vectors: np.ndarray, centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """The command (..., 3) whose stroke vectors best match `vectors` (least squares).

    The inverse of `stroke_vectors`: exact for vectors it produced.
    """
    t = np.asarray(stance_time, dtype=float)[..., None, None]
    velocity = np.asarray(vectors) / np.where(t > 0, t, np.inf)  # (..., 4, 2)
    rx, ry = centres[..., 0], centres[..., 1]
    # Unknowns (vx, vy, wz): vx − wz·ry = u_x, vy + wz·rx = u_y for each leg.
    mean_x, mean_y = rx.mean(-1), ry.mean(-1)
    dx, dy = rx - mean_x[..., None], ry - mean_y[..., None]
    ux, uy = velocity[..., 0], velocity[..., 1]
    wz = ((ux - ux.mean(-1)[..., None]) * -dy + (uy - uy.mean(-1)[..., None]) * dx).sum(-1)
    wz = wz / np.maximum((dx * dx + dy * dy).sum(-1), 1e-12)
    vx = ux.mean(-1) + wz * mean_y
    vy = uy.mean(-1) - wz * mean_x
    return np.stack((vx, vy, wz), axis=-1)


@dataclass(frozen=True)
class StepLimits:
    """Each leg's maximum stroke length by direction of travel (the paper's Fig. 7).

    ``length`` (N, 4, K) m for ``directions`` (K,) rad, evenly spaced from 0 (forward),
    counter-clockwise (π/2 = left).
    """

    directions: np.ndarray
    length: np.ndarray

    def along(self, vectors: np.ndarray) -> np.ndarray:
        """Maximum length (N, 4) in the direction of each stroke vector (N, 4, 2)."""
        count = len(self.directions)
        angle = np.arctan2(vectors[..., 1], vectors[..., 0]) % (2 * np.pi)
        position = angle / (2 * np.pi) * count
        below = np.floor(position).astype(int) % count
        above = (below + 1) % count
        weight = position - np.floor(position)
        low = np.take_along_axis(self.length, below[..., None], -1)[..., 0]
        high = np.take_along_axis(self.length, above[..., None], -1)[..., 0]
        return low + (high - low) * weight

    def scale(self, vectors: np.ndarray) -> np.ndarray:
        """The factor (N,) in [0, 1] that brings every leg's stroke vector within its limit."""
        size = np.hypot(vectors[..., 0], vectors[..., 1])
        limit = self.along(vectors)
        ratio = np.where(size > limit, limit / np.maximum(size, 1e-12), 1.0)
        return ratio.min(axis=-1)


DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "forward": (1.0, 0.0, 0.0),
    "backward": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
    "sideways": (0.0, -1.0, 0.0),  # the paper's positive sideways is to the right
    "turn": (0.0, 0.0, -1.0),  # the paper's positive turn is to the right (clockwise)
    "turn_left": (0.0, 0.0, 1.0),
}
"""Named directions of travel for `largest_command`, as unit (vx, vy, wz) commands."""


def largest_command(
    gaits: GaitArrays, limits: StepLimits, direction: str | Sequence[float]
) -> np.ndarray:
    """The largest command (N, 3) along a direction that every leg's step limit allows.

    Stroke vectors grow linearly with the command, so the answer is the unit command times the
    smallest ratio of a leg's limit to its stroke length per unit command.
    """
    if isinstance(direction, str):
        if direction not in DIRECTIONS:
            raise ValueError(
                f"unknown direction {direction!r}; choose from {', '.join(DIRECTIONS)}"
            )
        direction = DIRECTIONS[direction]
    unit = np.broadcast_to(np.asarray(direction, dtype=float), (len(gaits.gaits), 3))
    vectors = stroke_vectors(unit, gaits.centres, gaits.stance_time)
    size = np.hypot(vectors[..., 0], vectors[..., 1])
    ratio = np.where(size > 0, limits.along(vectors) / np.maximum(size, 1e-12), np.inf)
    return unit * ratio.min(axis=-1)[:, None]


@dataclass(frozen=True)
class GaitArrays:
    """A batch of N gaits as arrays, in the shapes the motion frame uses (legs fl, fr, rl, rr)."""

    gaits: tuple[Gait, ...]
    period: np.ndarray  # (N,) s
    power_ratio: np.ndarray  # (N,)
    offsets: np.ndarray  # (N, 4) phase offsets
    lift: np.ndarray  # (N, 4) m
    shapes: tuple[stroke.Shape, ...]
    posture: Posture
    profile: tuple[np.ndarray, ...]  # the trapezoid's (rise, fall, lead), (N, 4) each
    reach_only: np.ndarray  # (N,) True where the step limit is `StepLimit.REACH`
    lead: np.ndarray  # (N, 4) s, how far each leg's targets lead the gait clock

    @classmethod
    def of(cls, robot: Robot, gaits: Sequence[Gait]) -> GaitArrays:
        gaits = tuple(gaits)

        def column(field: str) -> np.ndarray:
            return np.array([getattr(gait, field) for gait in gaits], dtype=float)

        front_lift, back_lift = column("front_lift"), column("back_lift")
        posture = Posture.of(
            robot,
            column("front_height"),
            column("back_height"),
            np.array([gait.front_foot for gait in gaits]),
            np.array([gait.back_foot for gait in gaits]),
        )
        return cls(
            gaits=gaits,
            period=column("period"),
            power_ratio=column("power_ratio"),
            offsets=np.array([gait.leg_phase_offsets for gait in gaits]),
            lift=np.stack((front_lift, front_lift, back_lift, back_lift), axis=-1),
            shapes=tuple(stroke.Shape(gait.stroke) for gait in gaits),
            posture=posture,
            profile=tuple(
                np.repeat(column(field)[:, None], 4, axis=1)
                for field in ("swing_rise", "swing_fall", "swing_lead")
            ),
            reach_only=np.array([gait.step_limit == StepLimit.REACH for gait in gaits]),
            lead=np.stack([column("front_lead")] * 2 + [column("back_lead")] * 2, axis=-1),
        )

    @property
    def stance_time(self) -> np.ndarray:
        """β · T (N,) s: how long each paw is on the floor per stroke."""
        return self.power_ratio * self.period

    @property
    def centres(self) -> np.ndarray:
        """Stroke centres (N, 4, 2) in the level frame, m."""
        return self.posture.neutral[..., :2]

    @cached_property
    def shape_groups(self) -> list[tuple[stroke.Shape, np.ndarray]]:
        """Each stroke shape in the batch with the (N,) mask of the gaits that use it."""
        return [
            (shape, np.array([s is shape for s in self.shapes]))
            for shape in dict.fromkeys(self.shapes)
        ]

    def stroke_ends(self, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Landing and leaving positions (N, ..., 4, 3) for stroke vectors (N, ..., 4, 2).

        Each stroke lands half its vector ahead of its centre and leaves half a vector behind,
        on the floor.
        """
        extra = vectors.ndim - 3
        half = np.zeros((*vectors.shape[:-1], 3))
        half[..., :2] = 0.5 * vectors
        neutral = self.posture.neutral[(slice(None),) + (None,) * extra]
        return neutral + half, neutral - half

    def paw_positions(
        self, phase: np.ndarray, landing: np.ndarray, leaving: np.ndarray
    ) -> np.ndarray:
        """Level-frame paw positions (N, ..., 4, 3) at leg phases (N, ..., 4)."""
        extra = phase.ndim - 2
        per_leg = (slice(None), *(None,) * extra, slice(None))
        lift = self.lift[per_leg]
        profile = tuple(part[per_leg] for part in self.profile)
        beta = self.power_ratio[(slice(None),) + (None,) * (extra + 1)]
        if len(self.shape_groups) == 1:
            return stroke.paw_position(self.shapes[0], phase, landing, leaving, lift, beta, profile)
        landing, leaving = np.broadcast_arrays(landing, leaving)
        phase, lift, beta, *profile = np.broadcast_arrays(phase, lift, beta, *profile)
        paws = np.empty(landing.shape)
        for shape, rows in self.shape_groups:
            paws[rows] = stroke.paw_position(
                shape,
                phase[rows],
                landing[rows],
                leaving[rows],
                lift[rows],
                beta[rows],
                tuple(part[rows] for part in profile),
            )
        return paws


class _StrokeSampler:
    """Samples whole strokes of N gaits and checks them against the legs' limits."""

    def __init__(self, robot: Robot, gaits: GaitArrays, samples: int) -> None:
        self.legs = kinematics.LegSet.of(list(robot.legs.values()))
        self.gaits = gaits
        count = len(gaits.gaits)
        # Phases per gait: uniform samples plus lift-off at β, sorted; (N, S).
        phases = np.concatenate(
            (
                np.broadcast_to(np.arange(samples) / samples, (count, samples)),
                gaits.power_ratio[:, None],
            ),
            axis=1,
        )
        phases = np.sort(np.minimum(phases, np.nextafter(1.0, 0.0)), axis=1)
        gaps = np.diff(phases, axis=1, append=phases[:, :1] + 1.0) * gaits.period[:, None]
        self.gaps = np.where(gaps > 0, gaps, np.inf)  # β on a sample: the same point twice
        self.leg_phases = (phases[:, :, None] + gaits.offsets[:, None, :]) % 1.0  # (N, S, 4)

    def joints(self, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stroke vectors (N, K, 4, 2) -> joint angles (N, K, S, 4, 3), reachable, speeds."""
        count, directions = vectors.shape[:2]
        samples = self.leg_phases.shape[1]
        vectors = np.broadcast_to(vectors[:, :, None], (count, directions, samples, 4, 2))
        phase = np.broadcast_to(self.leg_phases[:, None], vectors.shape[:-1])
        gaits = self.gaits
        paws = gaits.paw_positions(phase, *gaits.stroke_ends(vectors))  # (N, K, S, 4, 3)
        joint, reachable = kinematics.solve(self.legs, gaits.posture.leg_frame(paws))
        speed = np.abs(np.roll(joint, -1, axis=2) - joint) / self.gaps[:, None, :, None, None]
        return joint, reachable, speed

    def feasible(self, vectors: np.ndarray) -> np.ndarray:
        """(N, K, 4) True where the whole stroke is reachable, in range and slow enough (for
        gaits whose step limit is `StepLimit.REACH`, reachable and in range)."""
        joint, reachable, speed = self.joints(vectors)
        inside = kinematics.within_limits(self.legs, joint)
        slow = np.all(speed <= self.legs.max_speed * (1 + 1e-6), axis=-1)
        slow |= self.gaits.reach_only[:, None, None, None]
        return np.all(reachable & inside & slow, axis=2)


def step_limits(
    robot: Robot,
    gaits: GaitArrays,
    directions: int = 36,
    samples: int = 32,
    iterations: int = 14,
) -> StepLimits:
    """Each leg's maximum stroke length in `directions` evenly spaced directions of travel.

    For every direction a bisection finds the longest stroke whose `samples` points over one
    period (plus the exact lift-off point) are reachable, inside the joint ranges, and need no
    joint speed above its limit between consecutive samples (the last only for gaits whose
    `step_limit` is `joint_speed`), times the gait's `step_fraction`. Zero where even stepping
    in place is impossible at this posture (`why_stuck` says why).
    """
    sampler = _StrokeSampler(robot, gaits, samples)
    angles = np.arange(directions) * (2 * np.pi / directions)
    unit = np.stack((np.cos(angles), np.sin(angles)), axis=-1)[None, :, None, :]  # (1, K, 1, 2)
    low = np.zeros((len(gaits.gaits), directions, 4))
    high = np.full_like(low, 2.0 * float(np.max(sampler.legs.l2 + sampler.legs.l3)))
    possible = sampler.feasible(low[..., None] * unit)
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        ok = sampler.feasible(middle[..., None] * unit)
        low = np.where(ok, middle, low)
        high = np.where(ok, high, middle)
    fraction = np.array([gait.step_fraction for gait in gaits.gaits])[:, None, None]
    length = np.where(possible, low, 0.0) * fraction
    return StepLimits(angles, np.swapaxes(length, 1, 2))  # (N, 4, K)


def can_step_in_place(robot: Robot, gaits: GaitArrays, samples: int = 32) -> np.ndarray:
    """(N, 4) whether each leg's whole stroke with a zero step is reachable, in range and slow
    enough: the cheap test of a gait's feasibility (a few ms), before its step limits."""
    sampler = _StrokeSampler(robot, gaits, samples)
    return sampler.feasible(np.zeros((len(gaits.gaits), 1, 4, 2)))[:, 0]


def why_stuck(robot: Robot, gaits: GaitArrays, row: int, leg: int) -> str:
    """Why leg `leg` of gait `row` cannot even step in place: the first limit it breaks."""
    sampler = _StrokeSampler(robot, gaits, samples=32)
    joint, reachable, speed = sampler.joints(np.zeros((len(gaits.gaits), 1, 4, 2)))
    joint, reachable, speed = (
        joint[row, 0, :, leg],
        reachable[row, 0, :, leg],
        speed[row, 0, :, leg],
    )
    names = robot.legs[LEG_NAMES[leg]].joints
    if not reachable.all():
        return (
            "its stroke centre or lifted paw is out of reach at this body height and foot position"
        )
    lower, upper = sampler.legs.lower[leg], sampler.legs.upper[leg]
    for index, joint_spec in enumerate(names):
        angles = joint[:, index]
        if angles.min() < lower[index] or angles.max() > upper[index]:
            return (
                f"{joint_spec.name} would need {np.degrees(angles.min()):.1f}° to "
                f"{np.degrees(angles.max()):.1f}°, outside its range "
                f"{np.degrees(lower[index]):.1f}° to {np.degrees(upper[index]):.1f}°"
            )
    peak = speed.max(axis=0)
    index = int(np.argmax(peak / sampler.legs.max_speed[leg]))
    return (
        f"its swing needs {names[index].name} at {peak[index]:.2f} rad/s, above its limit "
        f"{sampler.legs.max_speed[leg][index]:.3f} rad/s: lower the lift height, or give the "
        "swing more time (longer period, smaller power ratio), or choose a smoother stroke"
    )


def stance_speed_limit(
    robot: Robot, gaits: GaitArrays, direction: str | Sequence[float] = "forward"
) -> np.ndarray:
    """The physical limit of walking speed at each gait's posture (N,), m/s (or rad/s).

    In stance a paw moves against the body's motion; through the leg's Jacobian that paw speed
    needs joint speeds, and the recommended joint speed limits bound it. This is the largest
    speed along `direction` (a name from `DIRECTIONS` or a unit command) for which every leg,
    at its stroke centre, needs no joint faster than its limit. Swing, reach and dynamics are
    left out: no gait can walk faster than this, whatever its stroke.
    """
    if isinstance(direction, str):
        direction = DIRECTIONS[direction]
    unit = np.asarray(direction, dtype=float)
    legs = kinematics.LegSet.of(list(robot.legs.values()))
    centres = gaits.posture.neutral  # (N, 4, 3)
    angles, _ = kinematics.solve(legs, gaits.posture.leg_frame(centres))
    jacobian = kinematics.jacobian(legs, angles)  # (N, 4, 3, 3)
    # Paw velocity in the level frame for a unit command: −(v + ω × r), horizontal.
    velocity = np.zeros(centres.shape)
    velocity[..., 0] = -(unit[0] - unit[2] * centres[..., 1])
    velocity[..., 1] = -(unit[1] + unit[2] * centres[..., 0])
    in_leg = (gaits.posture.to_leg @ velocity[..., None])[..., 0]
    rates = np.linalg.solve(jacobian, in_leg[..., None])[..., 0]  # joint rad/s per unit command
    allowed = legs.max_speed / np.maximum(np.abs(rates), 1e-12)
    return allowed.min(axis=(-1, -2))
