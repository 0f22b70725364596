"""How long may each leg's step be, and why can a leg not step at all? (paper Fig. 7)

Each leg's maximum step is computed, not drawn: for each direction of travel, the longest
stroke for which every sampled point of the leg's whole stroke (stance and swing, with the
gait's shape and lift) is reachable, inside the joint ranges, and moves no joint faster than its
speed limit. A command whose strokes exceed a limit is scaled down as a whole, keeping its
direction; the scale factor tells the caller by how much. `StepLimits.scale` computes it from
the limits between samples interpolated linearly in angle; `ScaleTable`, what the motion
engine uses every frame, from straight edges between the samples: equal at the samples, never
looser between them, and a few array operations a command.
`can_step_in_place` is the cheap test of a gait's feasibility, and `why_stuck` names the first
limit a leg that fails it breaks. `check_gaits` is what a robot checks before it walks a gait
(the engine's validation); `walkable` says, computed and never declared, whether this robot can
walk a gait at all, and why not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadgait import kinematics
from quadgait.command import DIRECTIONS, unit_command
from quadgait.gait import Gait, GaitError, check
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import LEG_NAMES, Robot
from quadgait.walk import stroke_map


@dataclass(frozen=True)
class StepLimits:
    """Each leg's maximum stroke length by direction of travel (the paper's Fig. 7).

    ``length`` (N, 4, K) m for ``directions`` (K,) rad, evenly spaced from 0 (forward),
    counter-clockwise (π/2 = left): the share of the reach a gait uses (`step_fraction`,
    `side_scale`). ``reach`` (N, 4, K), where known: the whole reachable stroke, which a turn
    that counts shorter than it is (`turn_scale`) must still keep within.
    """

    directions: np.ndarray
    length: np.ndarray
    reach: np.ndarray | None = None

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


# A gauge for a sector no stroke can enter (an end of its edge at zero length), per metre.
_CLOSED = 1e9


@dataclass(frozen=True)
class ScaleTable:
    """The step limits as the motion frame applies them: per leg, a polygon over its direction
    of travel, held as one gauge per sector so that a new command costs a few array operations.

    The polygon joins the sampled limits `StepLimits.length` with straight edges. At a sample it
    is the limit itself; between two it lies inside the linear interpolation `StepLimits.along`
    (never looser): for samples a, b at angles 0 and Δ ≤ π, the edge's radius r at angle θ
    obeys 1/r = sin θ/(b sin Δ) + sin(Δ−θ)/(a sin Δ) ≥ s/b + (1−s)/a ≥ 1/((1−s)a + s b), with
    s = θ/Δ (sin is concave, 1/x convex). The edge of sector k is n·v ≤ h, n its outward
    normal and h = n·(sample k) ≥ 0; a stroke vector v in that sector needs the scale
    h / (n·v) to reach it, so the table holds n/h per sector: its *gauge* g = (n/h)·v is
    above 1 exactly where v is too long, and the command's scale is 1/max(1, g) over the legs.
    A sector with an end at zero length admits no stroke (its gauge is huge).

    Built with the gait (`of`); `gauge` takes the legs' stroke vectors as `walk.stroke_map`
    gives them, (N, 8): x of fl, fr, rl, rr, then y.
    """

    gauge_x: np.ndarray  # (N·4·(2K+1),) per sector, twice round and one more: no modulo
    gauge_y: np.ndarray
    start: np.ndarray  # (N, 4) where each leg's sectors start in the gauges, plus K
    per_radian: float  # K / 2π

    @classmethod
    def of(cls, limits: StepLimits) -> ScaleTable:
        length = limits.length  # (N, 4, K)
        count = length.shape[-1]
        px, py = length * np.cos(limits.directions), length * np.sin(limits.directions)
        qx, qy = np.roll(px, -1, axis=-1), np.roll(py, -1, axis=-1)
        nx, ny = qy - py, px - qx  # outward: the samples run counter-clockwise
        reach = nx * px + ny * py  # cross(sample k, sample k+1) ≥ 0
        open_ = reach > 0
        middle = limits.directions + np.pi / count
        gauge_x = np.where(open_, nx / np.where(open_, reach, 1.0), _CLOSED * np.cos(middle))
        gauge_y = np.where(open_, ny / np.where(open_, reach, 1.0), _CLOSED * np.sin(middle))
        rows = length.shape[0] * 4
        start = np.arange(rows, dtype=float).reshape(-1, 4) * (2 * count + 1) + count

        def twice_round(gauge: np.ndarray) -> np.ndarray:
            return np.concatenate((gauge, gauge, gauge[..., :1]), axis=-1).ravel()

        return cls(twice_round(gauge_x), twice_round(gauge_y), start, count / (2 * np.pi))

    def gauge(self, vectors: np.ndarray) -> np.ndarray:
        """(N,) the largest gauge over the legs for stroke vectors (N, 8): above 1, too long."""
        x, y = vectors[:, :4], vectors[:, 4:]
        # arctan2 is in [−π, π]: with K added the sector number is in [K/2, 3K/2], floored
        # by the cast (positive), inside the table without a modulo.
        sector = (np.arctan2(y, x) * self.per_radian + self.start).astype(np.intp)
        gauge = self.gauge_x.take(sector) * x + self.gauge_y.take(sector) * y
        return gauge.max(axis=1)

    def scale(self, vectors: np.ndarray) -> np.ndarray:
        """The factor (N,) in (0, 1] that brings every leg's stroke vector (N, 8) onto or
        inside its polygon."""
        return np.reciprocal(np.maximum(self.gauge(vectors), 1.0))

    def scale_one(self, vector: Sequence[float]) -> float:
        """`scale` for the first robot's 8 stroke-vector numbers, in plain floats: a joystick's
        frame, where each of `scale`'s dozen NumPy calls on 4 numbers costs more than all of
        this (1 µs against 6). The same lookup, tested equal to `scale`."""
        gauge_x, gauge_y, start = self._first_row
        top = 1.0
        for leg in range(4):
            x, y = vector[leg], vector[leg + 4]
            sector = int(math.atan2(y, x) * self.per_radian + start[leg])
            gauge = gauge_x[sector] * x + gauge_y[sector] * y
            if gauge > top:
                top = gauge
        return 1.0 / top

    @cached_property
    def _first_row(self) -> tuple[list[float], list[float], list[float]]:
        size = len(self.gauge_x) // len(self.start)
        return (
            self.gauge_x[:size].tolist(),
            self.gauge_y[:size].tolist(),
            self.start[0].tolist(),
        )


def turn_scales(gaits: GaitArrays) -> np.ndarray:
    """(N,) each gait's `turn_scale`."""
    return np.array([gait.turn_scale for gait in gaits.gaits], dtype=float)


def shared_map(to_stroke: np.ndarray, turn_scale: np.ndarray) -> np.ndarray:
    """(N, 3, 8) the command's map to the stroke vectors that are held to the shares
    (`StepLimits.length`): the stroke vectors' own (`walk.stroke_map`, (N, 3, 8)), with the
    turn's divided by the gait's `turn_scale` (N,)."""
    shared = np.array(to_stroke, dtype=float)
    shared[:, 2] /= np.asarray(turn_scale, dtype=float)[:, None]
    return shared


def command_gauge(
    to_stroke: np.ndarray, turn_scale: np.ndarray, limits: StepLimits, commands: np.ndarray
) -> np.ndarray:
    """(N,) how far commands (N, 3) reach past the step limits, as the motion engine measures
    it: above 1, the command is that many times too large and is scaled down as a whole.

    `to_stroke` (N, 3, 8) is the gaits' `walk.stroke_map`, `turn_scale` (N,) their
    `turn_scale`. The strokes, with the turn's counted `turn_scale` times shorter, are held to
    the shares (a `ScaleTable` of `limits.length`); where a gait turns on a larger share than
    it translates, the strokes themselves to the whole reach (`limits.reach`) as well.
    """
    commands = np.asarray(commands, dtype=float)
    turn_scale = np.asarray(turn_scale, dtype=float)
    shared = (commands[:, None] @ shared_map(to_stroke, turn_scale))[:, 0]
    gauge = ScaleTable.of(limits).gauge(shared)
    if limits.reach is not None and np.any(turn_scale > 1.0):
        strokes = (commands[:, None] @ to_stroke)[:, 0]
        whole = ScaleTable.of(StepLimits(limits.directions, limits.reach)).gauge(strokes)
        gauge = np.maximum(gauge, np.where(turn_scale > 1.0, whole, 0.0))
    return gauge


def largest_command(
    gaits: GaitArrays, limits: StepLimits, direction: str | Sequence[float]
) -> np.ndarray:
    """The largest command (N, 3) along a direction that every leg's step limit allows, as the
    motion engine applies the limits (`command_gauge`): a larger command is scaled down.

    direction: a name from `quadgait.command.DIRECTIONS`, or a unit command (vx, vy, wz).

    Stroke vectors grow linearly with the command, so the answer is the unit command divided
    by its gauge.
    """
    unit = np.broadcast_to(np.asarray(unit_command(direction), dtype=float), (len(gaits.gaits), 3))
    to_stroke = stroke_map(gaits.centres, gaits.stance_time)
    gauge = command_gauge(to_stroke, turn_scales(gaits), limits, unit)
    return unit * np.where(gauge > 0, 1.0 / np.maximum(gauge, 1e-300), np.inf)[:, None]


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
    `step_limit` is `joint_speed`), times the share the gait uses: `step_fraction` forward and
    backward, `step_fraction` × `side_scale` (at most 1) sideways, and between them the ellipse
    through both, 1/√((cos θ/fx)² + (sin θ/fy)²) at direction θ (the whole reach is kept too,
    for `turn_scale`). Zero where even stepping in place is impossible at this posture
    (`why_stuck` says why).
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
    along = np.array([gait.step_fraction for gait in gaits.gaits])[:, None, None]
    scale = np.array([gait.side_scale for gait in gaits.gaits])[:, None, None]
    side = np.minimum(1.0, along * scale)
    fraction = 1.0 / np.hypot(np.cos(angles)[:, None] / along, np.sin(angles)[:, None] / side)
    reach = np.swapaxes(np.where(possible, low, 0.0), 1, 2)  # (N, 4, K)
    return StepLimits(angles, reach * np.swapaxes(fraction, 1, 2), reach)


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
