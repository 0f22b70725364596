"""Where is the paw at this phase of its stroke? (paper §4, "Leg motion", Fig. 2)

A *stroke* is the paw's closed path over one period, set by the landing and leaving positions
(where the paw touches down and lifts off), the lift height, the power ratio β (the fraction of the
period the paw is on the floor) and the shape of the swing.

Phase convention (phase in periods, taken modulo 1):

* phase 0 is touchdown at `landing`;
* for phase in [0, β) the paw is in stance: it moves on the straight line from `landing` to
  `leaving` at constant speed (paper §4);
* for phase in [β, 1) it swings back from `leaving` to `landing` along the chosen shape, rising
  to `lift_height` above the straight line between them (the ground).

Positions are (..., 3) arrays x, y, z in metres in a level frame (z up); landing and leaving
normally share the same z. The functions are pure, work on NumPy arrays and broadcast over any
leading shape.

Every shape is written as two numbers per paw: c, where the paw is along the chord from `landing`
(c = 0) to `leaving` (c = 1), and v, its height above the chord in metres. The paw is then

    landing + c · (leaving − landing) + v · z        (`on_stroke`)

Stance runs c from 0 to 1 with v = 0; the swing brings c back from 1 to 0.

`progress` runs every 8 ms motion frame on four legs. On arrays that small each NumPy call
costs about 0.4 µs whatever the size, so the formulas use as few calls as they can: no `np.where`
and no masks. Stance and swing share one expression, because every swing formula gives the
stance value when its swing fraction is 0.
"""

from __future__ import annotations

import enum
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "BEZIER_MIN_POWER_RATIO",
    "DEFAULT_SWING_PROFILE",
    "UP",
    "Shape",
    "Timing",
    "in_stance",
    "on_stroke",
    "paw_position",
    "progress",
    "sample",
]


class Shape(enum.StrEnum):
    """The shape of the swing, the part of the stroke in the air."""

    RECTANGLE = "rectangle"
    """Paper Fig. 2: straight up, straight across, straight down, at constant speed."""
    HERMITE = "hermite"
    """Paper Fig. 2: cubic Hermite spline through leaving, apex and landing; smooth at the apex."""
    HALF_ELLIPSE = "half_ellipse"
    """Half-ellipse locus (UT Austin Villa style)."""
    BEZIER = "bezier"
    """Quartic Bezier (MIT Cheetah / CHAMP style) that starts and ends at the stance velocity."""
    TRAPEZOID = "trapezoid"
    """For speed: up in the first `rise` of the swing, across, down in its last `fall`."""


BEZIER_MIN_POWER_RATIO = 0.1
"""Below this β the Bezier swing is computed as if β were this value (see `_bezier`)."""
DEFAULT_SWING_PROFILE = (0.25, 0.25, 0.0)
"""The trapezoid's rise, fall and lead as fractions of the swing, where a caller gives none."""
UP = np.array([0.0, 0.0, 1.0])
"""The level frame's z, up: `on_stroke`'s `up` there."""

# Constants as 0-d arrays: a ufunc takes these about 0.2 µs faster than Python floats.
_ZERO = np.array(0.0)
_ONE = np.array(1.0)
_HALF = np.array(0.5)
_PI = np.array(np.pi)
_SIXTEEN = np.array(16.0)
_BEZIER_FLOOR = np.array(BEZIER_MIN_POWER_RATIO)
# Guards for dividing by β and by 1 − β when β is 0 or 1. Adding 1e-300 changes no β above
# ~1e-284. Using one ulp above 1 changes 1 − β by one ulp, so swing fractions are exact to ~1e-16.
_TINY = np.array(1e-300)
_ONE_PLUS = np.array(np.nextafter(1.0, 2.0))
# Phase modulo 1: np.mod is one call, but on large arrays it costs ~15 ns per element against
# ~1.5 ns for phase − floor(phase), so arrays larger than this take the two calls instead.
_LARGE = 64

_maximum = np.maximum
_minimum = np.minimum
_mod = np.mod
_floor = np.floor
_cos = np.cos
_sin = np.sin
_subtract = np.subtract
_hypot = np.hypot


# The swing shapes. Each one takes
#   u       stance fraction: phase / β in stance, exactly 1 from lift-off on;
#   s       swing fraction: 0 in stance, (phase − β) / (1 − β) in the swing, in [0, 1];
#   length  the horizontal length of leaving − landing (...) m (only the rectangle uses it);
#   lift (...) m;  power_ratio β (...);
#   profile (rise, fall, lead) fractions of the swing (...) (only the trapezoid uses them);
# and returns (c, v) as in the module docstring. In stance that is (u, 0), and at s = 0 and s = 1
# it is (1, 0) and (0, 0).


def _rectangle(
    u: np.ndarray,
    s: np.ndarray,
    length: ArrayLike | None,
    lift: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...],
) -> tuple[np.ndarray, np.ndarray]:
    # Fig. 2's rectangle: up by lift, across parallel to the chord, down by lift, at constant
    # speed. So the swing time splits by path length 2 lift + D, with D the chord's horizontal
    # length (its length when landing and leaving are at the same height, as they normally
    # are). After travelling d = s (2 lift + D) the paw is min(d, lift, 2 lift + D − d) high.
    # It still has g = lift + D − d to go across, so c = clip(g / D, 0, 1): 1 on the way up,
    # 0 on the way down. In stance d = 0 and g / D ≥ 1 > u, so min(clip, u) gives u there. In
    # the swing u = 1, so it gives the clip.
    to_across_end = length + lift
    path = to_across_end + lift
    travelled = s * path
    # The guard matters only for D = 0 (stepping in place), where c multiplies a zero step.
    along = _minimum(_maximum((to_across_end - travelled) / (length + _TINY), _ZERO), u)
    return along, _minimum(_minimum(travelled, path - travelled), lift)


def _hermite(
    u: np.ndarray,
    s: np.ndarray,
    length: ArrayLike | None,
    lift: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...],
) -> tuple[np.ndarray, np.ndarray]:
    # Fig. 2's Hermite curve through leaving P0, apex P1 (chord midpoint + lift·z) and landing
    # P2. It is two cubic Hermite segments p(t) = h00 Pa + h10 ma + h01 Pb + h11 mb, t in
    # [0, 1], with Catmull-Rom tangents m0 = P1 − P0, m1 = (P2 − P0) / 2 and m2 = P2 − P1.
    # m1 lies along the chord (it is horizontal) and both segments use it. So the curve is C1 at
    # the apex and the apex is its highest point. Along the chord the result is linear:
    # c = 1 − s. In height, with t = 1 − |2s − 1| (0 at the ends, 1 at the apex),
    #     v = lift · (t + t² − t³).
    # This rises monotonically (dv/dt = (1 − t)(1 + 3t) ≥ 0) to exactly lift at t = 1.
    along = u - s  # 1 − s in the swing, u in stance
    half_t = _minimum(along, s)  # min(s, 1 − s) in the swing, 0 in stance
    t = half_t + half_t
    return along, lift * t * (_ONE + t * (_ONE - t))


def _half_ellipse(
    u: np.ndarray,
    s: np.ndarray,
    length: ArrayLike | None,
    lift: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...],
) -> tuple[np.ndarray, np.ndarray]:
    # Half-ellipse locus: (1 − cos πs) / 2 along the chord from leaving, height lift · sin πs.
    # c = u (1 + cos πs) / 2 is u in stance (s = 0) and (1 + cos πs) / 2 in the swing (u = 1).
    angle = s * _PI
    return u * (_ONE + _cos(angle)) * _HALF, lift * _sin(angle)


def _bezier(
    u: np.ndarray,
    s: np.ndarray,
    length: ArrayLike | None,
    lift: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...],
) -> tuple[np.ndarray, np.ndarray]:
    # Quartic Bezier B(s) = Σ Pi · C(4, i) s^i (1 − s)^(4 − i). Its control points, written as
    # (fraction of the chord from leaving toward landing, fraction of lift), with r = (1 − β) / β:
    #     P0 = (0, 0)   P1 = (−r/4, 0)   P2 = (1/2, 8/3)   P3 = (1 + r/4, 0)   P4 = (1, 0)
    # Ends: B'(0) = 4 (P1 − P0) and B'(1) = 4 (P4 − P3) are −r along the chord and 0 in height.
    # That is d(paw)/d(phase) = (leaving − landing) / β, the stance velocity: the paw lifts off
    # and touches down moving with the ground, C1 with the stance line at both ends.
    # Height: only P2 is raised, so v = (8/3) lift · 6 s²(1 − s)² = lift · 16 s²(1 − s)². Its
    # maximum is at s = 1/2, where 6 s²(1 − s)² = 3/8, so the apex is exactly lift.
    # Along the chord from leaving the paw is at s + s (1 − s)(2s − 1) / β. It overshoots behind
    # leaving and beyond landing, and the overshoot grows as β shrinks (0.04 of the step at
    # β = 0.5, 0.21 at 0.25, 0.76 at 0.1). Below BEZIER_MIN_POWER_RATIO the curve is computed
    # with that ratio instead, and it no longer matches the stance velocity.
    along = u - s  # 1 − s in the swing, u in stance
    k = s * along  # s (1 − s) in the swing, 0 in stance
    along -= k * (s - along) / _maximum(power_ratio, _BEZIER_FLOOR)
    return along, lift * _SIXTEEN * (k * k)


def _trapezoid(
    u: np.ndarray,
    s: np.ndarray,
    length: ArrayLike | None,
    lift: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...],
) -> tuple[np.ndarray, np.ndarray]:
    # A swing designed for speed. A fast gait's paw lags its target (servo lag, the body's roll
    # over the supporting diagonal, and the rate limit on the targets), so a swing that rises
    # slowly leaves the paw on the floor for its first part: it scuffs, and a paw swept forward
    # while it still touches the floor brakes the body. The trapezoid goes up first, then
    # across, then down, as the paper's rectangle does, but on a schedule of its own: it
    # reaches full lift within `rise` of the swing, comes down in the last `fall`, and may start
    # rising `lead` (a fraction of the swing's duration) before lift-off, while the paw still
    # moves with the ground. With t = (phase − β) / (1 − β), the swing fraction extended back
    # into the stance (t = s + (u − 1) β / (1 − β)):
    #     v = lift · max(0, min((t + lead) / rise, 1, (1 − t) / fall)),
    #     c = min(u, clip((b − s) / (b − a), 0, 1)),  a = rise, b = 1 − fall,
    # across at constant speed between the end of the rise and the start of the fall (where
    # these overlap, a and b meet at the point that splits the swing as rise : fall). In stance
    # s = 0 and the clip is 1 ≥ u, so c = u. The fractions are the gait's `swing_rise`,
    # `swing_fall` and `swing_lead`; the engine's rate limit rounds the corners
    # (`quadgait.plots.commanded_stroke` gives the path it really commands).
    rise, fall, lead = profile
    t = s + (u - _ONE) * power_ratio / _maximum(_ONE - power_ratio, _TINY)
    height = _minimum(_minimum((t + lead) / rise, _ONE), (_ONE - t) / fall)
    split = rise / (rise + fall)
    start = _minimum(rise, split)
    end = _maximum(_ONE - fall, split)
    along = _minimum(_maximum((end - s) / _maximum(end - start, _TINY), _ZERO), u)
    return along, lift * _maximum(height, _ZERO)


_Swing = Callable[
    [np.ndarray, np.ndarray, ArrayLike | None, ArrayLike, ArrayLike, tuple[ArrayLike, ...]],
    tuple[np.ndarray, np.ndarray],
]
_SWINGS: dict[str, _Swing] = {
    Shape.RECTANGLE: _rectangle,
    Shape.HERMITE: _hermite,
    Shape.HALF_ELLIPSE: _half_ellipse,
    Shape.BEZIER: _bezier,
    Shape.TRAPEZOID: _trapezoid,
}


class Timing:
    """The power ratio's guarded forms, for a caller that evaluates many frames of one β.

    Passing a `Timing` as `progress`'s power_ratio saves three NumPy calls a frame; the phase
    must then already lie in [0, 1).
    """

    __slots__ = ("guarded", "power_ratio", "swing_rate")

    def __init__(self, power_ratio: ArrayLike) -> None:
        self.power_ratio = np.asarray(power_ratio, dtype=float)
        self.guarded = _maximum(self.power_ratio, _TINY)
        self.swing_rate = _ONE / (_ONE_PLUS - self.power_ratio)


def progress(
    shape: Shape | str,
    phase: ArrayLike,
    step_length: ArrayLike | None,
    lift_height: ArrayLike,
    power_ratio: ArrayLike | Timing,
    profile: tuple[ArrayLike, ...] = DEFAULT_SWING_PROFILE,
) -> tuple[np.ndarray, np.ndarray]:
    """Where the paw is along its stroke at `phase`, as (along, height), each (...).

    along: where the paw is on the chord, from `landing` (0) to `leaving` (1).
    height: how far above the chord it is, in m. The paw is
    landing + along · (leaving − landing) + height · z, which is what `paw_position` returns.
    Use this function to apply that map yourself, e.g. in another frame.

    step_length (...): the horizontal length of leaving − landing, in m. Only the rectangle uses
    it (its swing time splits by path length); for the other shapes it may be None.
    shape, phase, lift_height and power_ratio are as for `paw_position`. All broadcast.
    power_ratio may be a `Timing` made from it once; phase must then lie in [0, 1).
    profile: the trapezoid's (rise, fall, lead), fractions of the swing; others ignore it.

    Raises ValueError for an unknown shape, or for the rectangle without a step_length.
    """
    try:
        swing = _SWINGS[shape]
    except (KeyError, TypeError):
        raise ValueError(_unknown(shape)) from None
    if step_length is None and swing is _rectangle:
        raise ValueError("the rectangle stroke needs step_length")
    if isinstance(power_ratio, Timing):
        on_floor = _minimum(phase, power_ratio.guarded)
        return swing(
            on_floor / power_ratio.guarded,
            (phase - on_floor) * power_ratio.swing_rate,
            step_length,
            lift_height,
            power_ratio.power_ratio,
            profile,
        )
    return _progress(swing, phase, step_length, lift_height, power_ratio, profile)


def _progress(
    swing: _Swing,
    phase: ArrayLike,
    step_length: ArrayLike | None,
    lift_height: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...],
) -> tuple[np.ndarray, np.ndarray]:
    phase = phase - _floor(phase) if getattr(phase, "size", 0) > _LARGE else _mod(phase, _ONE)
    # Take the min with the guarded β, not β itself. Then β = 0 gives u = 1 at every phase but 0,
    # instead of 0 / tiny = 0.
    beta = _maximum(power_ratio, _TINY)
    on_floor = _minimum(phase, beta)  # time on the floor so far this stroke
    stance_fraction = on_floor / beta
    swing_fraction = (phase - on_floor) / (_ONE_PLUS - power_ratio)
    return swing(stance_fraction, swing_fraction, step_length, lift_height, power_ratio, profile)


def paw_position(
    shape: Shape | str,
    phase: ArrayLike,
    landing: ArrayLike,
    leaving: ArrayLike,
    lift_height: ArrayLike,
    power_ratio: ArrayLike,
    profile: tuple[ArrayLike, ...] = DEFAULT_SWING_PROFILE,
) -> np.ndarray:
    """The paw position (..., 3) in m at `phase` of its stroke.

    shape: the swing shape, one value for the whole call (a `Shape` or its string value).
    phase (...): in periods, taken modulo 1; 0 is touchdown at `landing`.
    landing, leaving (..., 3): where the paw touches down and lifts off, in m, level frame, z up.
    lift_height (...): how high the swing rises above the line from leaving to landing, in m.
    power_ratio (...): β in [0, 1], the fraction of the period on the floor.
    profile: (rise, fall, lead) (...), the trapezoid's, as fractions of the swing.

    All arguments broadcast. None of these produce NaN: β = 0 (always in the air; at phase 0
    exactly the paw is at `landing`), β = 1 (always on the floor; the swing takes no time), lift 0,
    and landing == leaving (the swing goes straight up and down).

    Raises ValueError for an unknown shape.
    """
    try:
        swing = _SWINGS[shape]
    except (KeyError, TypeError):
        raise ValueError(_unknown(shape)) from None
    step = _subtract(leaving, landing)
    # The rectangle's across segment: its horizontal length (the chord's, on level ground).
    length = _hypot(step[..., 0], step[..., 1]) if swing is _rectangle else None
    along, height = _progress(swing, phase, length, lift_height, power_ratio, profile)
    return on_stroke(along[..., None], height[..., None], landing, step, UP)


def on_stroke(
    along: ArrayLike,
    height: ArrayLike,
    landing: ArrayLike,
    step: ArrayLike,
    up: ArrayLike | None,
) -> np.ndarray:
    """The paw at (along, height) of its stroke: landing + along · step + height · up.

    The module docstring's formula, the one place it is written. step is leaving − landing and
    up the frame's ẑ; in the level frame the points are (..., 3) and up is (0, 0, 1). The map
    is affine, so the same formula holds in any frame the three terms are mapped into (the
    motion engine evaluates it in each leg's frame, one coordinate at a time). up None: no
    height term (a coordinate ẑ has no part in). All arguments broadcast.
    """
    paw = landing + along * step
    return paw if up is None else paw + height * up


def in_stance(phase: ArrayLike, power_ratio: ArrayLike) -> np.ndarray:
    """True (...) where the paw is on the floor, i.e. phase (modulo 1) in [0, β). Both broadcast."""
    phase = phase - _floor(phase) if getattr(phase, "size", 0) > _LARGE else _mod(phase, _ONE)
    return phase < power_ratio


def sample(
    shape: Shape | str,
    landing: ArrayLike,
    leaving: ArrayLike,
    lift_height: ArrayLike,
    power_ratio: ArrayLike,
    n: int = 200,
    profile: tuple[ArrayLike, ...] = DEFAULT_SWING_PROFILE,
) -> tuple[np.ndarray, np.ndarray]:
    """One stroke, for plots: phases (n,) evenly over [0, 1) and paw positions (n, 3) in m.

    landing and leaving (3,) in m, lift_height in m, power_ratio β, as for `paw_position`.
    """
    phases = np.arange(n) / n
    landing = np.asarray(landing, dtype=float)
    leaving = np.asarray(leaving, dtype=float)
    return phases, paw_position(shape, phases, landing, leaving, lift_height, power_ratio, profile)


def _unknown(shape: object) -> str:
    allowed = ", ".join(repr(member.value) for member in Shape)
    return f"unknown stroke shape {shape!r}; allowed shapes: {allowed}"
