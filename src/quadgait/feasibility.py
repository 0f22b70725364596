"""How long may each leg's step be, and why can a leg not step at all? (paper Fig. 7)

Each leg's maximum step is computed, not drawn: for each direction of travel, the longest
stroke for which every sampled point of the leg's whole stroke (stance and swing, with the
gait's shape and lift) is reachable, inside the joint ranges, and moves no joint faster than its
speed limit. A command whose strokes exceed a limit is scaled down as a whole, keeping its
direction (`StepLimits.scale`); the scale factor tells the caller by how much.
`can_step_in_place` is the cheap test of a gait's feasibility, and `why_stuck` names the first
limit a leg that fails it breaks. `check_gaits` is what a robot checks before it walks a gait
(the engine's validation); `walkable` says, computed and never declared, whether this robot can
walk a gait at all, and why not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadgait import kinematics
from quadgait.command import DIRECTIONS, unit_command
from quadgait.gait import Gait, GaitError, check
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import LEG_NAMES, Robot
from quadgait.walk import stroke_vectors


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


def largest_command(
    gaits: GaitArrays, limits: StepLimits, direction: str | Sequence[float]
) -> np.ndarray:
    """The largest command (N, 3) along a direction that every leg's step limit allows.

    direction: a name from `quadgait.command.DIRECTIONS`, or a unit command (vx, vy, wz).

    Stroke vectors grow linearly with the command, so the answer is the unit command times the
    smallest ratio of a leg's limit to its stroke length per unit command.
    """
    unit = np.broadcast_to(np.asarray(unit_command(direction), dtype=float), (len(gaits.gaits), 3))
    vectors = stroke_vectors(unit, gaits.centres, gaits.stance_time)
    size = np.hypot(vectors[..., 0], vectors[..., 1])
    ratio = np.where(size > 0, limits.along(vectors) / np.maximum(size, 1e-12), np.inf)
    return unit * ratio.min(axis=-1)[:, None]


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


def check_gaits(robot: Robot, gaits: Sequence[Gait]) -> GaitArrays:
    """The gaits as arrays, if this robot can run them: each inside the robot's gait limits
    (`gait.check`) and every leg able to step in place. Raises `GaitError` naming the gait, the
    leg and the first limit it breaks."""
    for gait in gaits:
        check(gait, robot)
    arrays = GaitArrays.of(robot, gaits)
    stuck = ~can_step_in_place(robot, arrays)  # (N, 4)
    if stuck.any():
        row, leg = np.argwhere(stuck)[0]
        reason = why_stuck(robot, arrays, row, leg)
        raise GaitError(
            f"gait {gaits[row].name!r}: leg {LEG_NAMES[leg]} cannot step in place: {reason}"
        )
    return arrays


@dataclass(frozen=True)
class Walkable:
    """Whether a robot can walk a gait; if not, why not (the robot's own words). `forward`:
    the largest forward command its step limits allow, m/s (what the body makes of it is for
    `quadgait walk` to measure)."""

    ok: bool
    why_not: str = ""
    forward: float = 0.0


def walkable(robot: Robot, gait: Gait) -> Walkable:
    """Whether this robot can walk this gait: the robot accepts it (`check_gaits`) and its step
    limits leave a step in some direction of travel. Costs one step-limit computation (tens of
    ms)."""
    try:
        arrays = check_gaits(robot, [gait])
    except GaitError as error:
        first, *rest = (line.strip() for line in str(error).splitlines() if line.strip())
        return Walkable(False, " ".join([first, "; ".join(rest)]).strip())
    limits = step_limits(robot, arrays)
    if any(np.abs(largest_command(arrays, limits, name)).max() > 0 for name in DIRECTIONS):
        return Walkable(True, forward=float(largest_command(arrays, limits, "forward")[0, 0]))
    return Walkable(
        False, "its step limits leave no step in any direction (every leg at its joint limits)"
    )
