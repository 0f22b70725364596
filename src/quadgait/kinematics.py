"""Where is the paw for these joint angles, and which angles put it there? (paper §3)

Closed-form forward and inverse kinematics of a 3-joint leg, batched over any leading shape.
Two chains are supported (`quadgait.robots.Chain`):

* rotator-abductor-knee, the paper's (Fig. 1, the AIBO). Leg frame: x forward, y outward from
  the body's centre line, z up, origin on the rotator axis. `forward` is exactly the paper's
  formula::

      x = l3 sin θ3 cos θ1 + (l2 + l3 cos θ3) cos θ2 sin θ1
      y = l1 + (l2 + l3 cos θ3) sin θ2
      z = l3 sin θ3 sin θ1 − (l2 + l3 cos θ3) cos θ2 cos θ1

  and `inverse` is its closed form, with θ1 computed by atan2 instead of the paper's
  tan⁻¹ ∓ cos⁻¹ (the same angle, without the quadrant and division-by-zero cases). As composed
  rotations: the rotator and the knee turn about −y, the abductor about x, all three positive
  angles moving the paw forward / outward.

* abductor-hip-knee (Pupper, SpotMicro, Unitree Go1/Go2). Same leg frame, origin on the
  abduction axis; abduction turns about +x (positive moves the paw outward), then the leg plane
  sits l1 outward, where hip and knee turn about +y (as in Unitree's URDF: positive hip angle
  swings the paw backward).

Reachability. For the paper's chain the paw's distance r from the point (0, l1, 0) must lie in
[|l2 − l3|, l2 + l3], and the sideways part |y − l1| must not exceed l2 + l3 cos θ3 (the
abductor alone moves the paw sideways). For the abductor-hip-knee chain y² + z² ≥ l1² and the
distance √(|p|² − l1²) from the hip must lie in [|l2 − l3|, l2 + l3].

Solution families: besides the knee branch (chosen by `knee`), `inverse` returns the standing
family — on the paper's chain cos θ2 ≥ 0, on the abductor-hip-knee chain the paw below the hip
in the leg plane.

Singular case: on the paper's chain, when x = z = 0 the rotator angle θ1 is free; `inverse` then
returns θ1 = 0. On the abductor-hip-knee chain with l1 = 0 and y = z = 0, θ1 = 0 likewise.

`inverse` raises `UnreachableError`; `solve` never raises and returns the nearest stretched
pose with a mask saying which points were reachable — for callers such as the motion engine that
must always produce a finite target. Neither returns NaN for finite input.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np

from quadgait.robots import Chain

_TOLERANCE = 1e-9
"""How far past a reach boundary (in cos θ3, or relative length) still counts as reachable."""


class LegGeometry(Protocol):
    """What kinematics needs of a leg: a `quadgait.robots.Leg` or a `LegSet`."""

    name: str | tuple[str, ...]
    chain: Chain
    l1: float | np.ndarray
    l2: float | np.ndarray
    l3: float | np.ndarray
    knee: int | np.ndarray


@dataclass(frozen=True)
class LegSet:
    """Several legs of one chain as arrays, so that one call solves all of them.

    Arrays have shape (n,) (lengths, knee) or (n, 3) (joint limits) and broadcast against paw or
    angle arrays of shape (..., n, 3).
    """

    name: tuple[str, ...]
    chain: Chain
    l1: np.ndarray
    l2: np.ndarray
    l3: np.ndarray
    knee: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    max_speed: np.ndarray

    @cached_property
    def limb_constants(self) -> tuple[np.ndarray, np.ndarray]:
        """l2² + l3² and 2·l2·l3, each (n,), computed once."""
        return self.l2 * self.l2 + self.l3 * self.l3, 2.0 * self.l2 * self.l3

    def tiled(self, shape: tuple[int, ...]) -> LegSet:
        """The same legs with every per-leg array repeated to `shape` (..., n), contiguous.

        Lets the motion engine work on operands of one shape, which NumPy handles fastest.
        """

        def tile(value: np.ndarray) -> np.ndarray:
            extra = value.shape[1:]
            return np.ascontiguousarray(np.broadcast_to(value, shape + extra))

        return LegSet(
            self.name,
            self.chain,
            *(tile(v) for v in (self.l1, self.l2, self.l3, self.knee)),
            *(tile(v) for v in (self.lower, self.upper, self.max_speed)),
        )

    @classmethod
    def of(cls, legs: Sequence) -> LegSet:
        """Stack `quadgait.robots.Leg` objects (all of one chain)."""
        chains = {leg.chain for leg in legs}
        if len(chains) != 1:
            raise ValueError(f"a LegSet needs legs of one chain, got {sorted(chains)}")
        return cls(
            name=tuple(leg.name for leg in legs),
            chain=chains.pop(),
            l1=np.array([leg.l1 for leg in legs]),
            l2=np.array([leg.l2 for leg in legs]),
            l3=np.array([leg.l3 for leg in legs]),
            knee=np.array([leg.knee for leg in legs], dtype=float),
            lower=np.array([leg.lower for leg in legs]),
            upper=np.array([leg.upper for leg in legs]),
            max_speed=np.array([leg.max_speed for leg in legs]),
        )


class UnreachableError(ValueError):
    """A paw target lies outside the leg's workspace."""

    def __init__(self, leg: str, point: np.ndarray, reason: str) -> None:
        self.leg = leg
        self.point = np.asarray(point, dtype=float)
        coordinates = ", ".join(f"{value:.4f}" for value in self.point)
        super().__init__(f"leg {leg}: paw ({coordinates}) m is out of reach: {reason}")


def reach_range(leg: LegGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Shortest and longest distance (m) the upper and lower limbs span: |l2 − l3|, l2 + l3."""
    return np.abs(np.asarray(leg.l2) - leg.l3), np.asarray(leg.l2) + leg.l3


def forward(leg: LegGeometry, angles: np.ndarray) -> np.ndarray:
    """Paw position (..., 3) m in the leg frame for joint angles (..., 3) rad (θ1, θ2, θ3)."""
    angles = np.asarray(angles, dtype=float)
    sin = np.sin(angles)
    cos = np.cos(angles)
    s1, s2, s3 = sin[..., 0], sin[..., 1], sin[..., 2]
    c1, c2, c3 = cos[..., 0], cos[..., 1], cos[..., 2]
    if leg.chain is Chain.ROTATOR_ABDUCTOR_KNEE:
        a = leg.l2 + leg.l3 * c3
        b = leg.l3 * s3
        ac2 = a * c2
        x = b * c1 + ac2 * s1
        y = leg.l1 + a * s2
        z = b * s1 - ac2 * c1
    else:
        s23 = np.sin(angles[..., 1] + angles[..., 2])
        c23 = np.cos(angles[..., 1] + angles[..., 2])
        x = -leg.l2 * s2 - leg.l3 * s23
        planar_z = -leg.l2 * c2 - leg.l3 * c23
        y = leg.l1 * c1 - planar_z * s1
        z = leg.l1 * s1 + planar_z * c1
    return np.stack((x, y, z), axis=-1)


def solve(
    leg: LegGeometry, paw: np.ndarray, knee: int | np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (..., 3) for paw positions (..., 3), and a reachable mask (...).

    Never raises for finite input and never returns NaN: an unreachable point gets the pose that
    stretches (or folds) the leg toward it. `knee` (+1 or -1, or an array) picks the branch of
    θ3; by default the leg's own walking branch `leg.knee`.
    """
    paw = np.asarray(paw, dtype=float)
    sign = leg.knee if knee is None else knee
    angles = np.empty(paw.shape)
    theta1, theta2, theta3, reachable = solve_components(
        leg, paw[..., 0], paw[..., 1], paw[..., 2], sign
    )
    angles[..., 0] = theta1
    angles[..., 1] = theta2
    angles[..., 2] = theta3
    upper = getattr(leg, "upper", None)
    if upper is not None and np.any(np.asarray(upper) > np.pi):
        # A joint whose range reaches past π (the Go1's hip) takes the turn that fits it.
        angles += _TWO_PI * ((angles < leg.lower) & (angles + _TWO_PI <= upper))
    return angles, reachable


def solve_components(
    leg: LegGeometry,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    knee: int | np.ndarray | None,
    check: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The closed form behind `solve`, on separate coordinate arrays: θ1, θ2, θ3, reachable.

    `knee` None means +1 everywhere. With `check` False the reachable mask is not computed
    (None); unreachable points still get finite, stretched poses. Angles come out in (−π, π].

    The motion engine calls this directly: each NumPy call costs about half a microsecond
    whatever the array size, twice that on strided or broadcast operands, so it passes
    contiguous arrays of one shape (the leg's lengths included), and differences of two angles
    are taken as one atan2 of the difference's sine and cosine.
    """
    l1, l2, l3 = leg.l1, leg.l2, leg.l3
    squares, product = _limb_constants(leg)  # l2² + l3², 2·l2·l3
    if leg.chain is Chain.ROTATOR_ABDUCTOR_KNEE:
        dy = y - l1
        cos3 = (x * x + dy * dy + z * z - squares) / product
        reachable = np.abs(cos3) <= _ONE_PLUS_TOLERANCE if check else None
        cos3 = np.fmin(np.fmax(cos3, _MINUS_ONE), _ONE)
        theta3 = np.arccos(cos3) if knee is None else np.arccos(cos3) * knee
        a = l2 + l3 * cos3
        # dy / a; a = 0 only with the knee folded past 90° (l3 > l2). The clamps use fmin/fmax,
        # which turn even a 0 / 0 into a bound: finite input never gives NaN.
        ratio = dy / (a + _TINY)
        if check:
            reachable &= np.abs(ratio) <= _ONE_PLUS_TOLERANCE
        theta2 = np.arcsin(np.fmin(np.fmax(ratio, _MINUS_ONE), _ONE))
        # θ1 = atan2(x, −z) − atan2(b, A), with b = l3 sin θ3 and A = a cos θ2 (paper §3).
        b = l3 * np.sin(theta3)
        big_a = a * np.cos(theta2)
        # x = z = 0: θ1 is free (paper §3). Both atan2 arguments are then ±0, and the tiny
        # offset makes θ1 = 0 whatever the zeros' signs; elsewhere it changes nothing.
        theta1 = np.arctan2(x * big_a + z * b, x * b - z * big_a + _TINY)
        return theta1, theta2, theta3, reachable
    yz2 = y * y + z * z
    plane2 = yz2 - l1 * l1
    reachable = plane2 >= -_TOLERANCE * l1 * l1 if check else None
    plane = np.sqrt(np.maximum(plane2, _ZERO))
    # θ1 = atan2(z, y) + atan2(plane, l1).
    theta1 = np.arctan2(z * l1 + y * plane, y * l1 - z * plane + _TINY)  # y = z = 0 (l1 = 0): 0
    cos3 = (x * x + plane2 - squares) / product
    if check:
        reachable &= np.abs(cos3) <= _ONE_PLUS_TOLERANCE
    cos3 = np.fmin(np.fmax(cos3, _MINUS_ONE), _ONE)
    theta3 = np.arccos(cos3) if knee is None else np.arccos(cos3) * knee
    # θ2 = atan2(−x, plane) − atan2(b, A), with b = l3 sin θ3 and A = l2 + l3 cos θ3.
    b = l3 * np.sin(theta3)
    big_a = l2 + l3 * cos3
    theta2 = np.arctan2(-x * big_a - plane * b, plane * big_a - x * b)
    return theta1, theta2, theta3, reachable


_ZERO = np.array(0.0)
_ONE = np.array(1.0)
_MINUS_ONE = np.array(-1.0)
_ONE_PLUS_TOLERANCE = np.array(1.0 + _TOLERANCE)
_TINY = np.array(1e-300)
_TWO_PI = np.array(2 * np.pi)


def _limb_constants(leg: LegGeometry) -> tuple[np.ndarray | float, np.ndarray | float]:
    if isinstance(leg, LegSet):
        return leg.limb_constants
    return leg.l2 * leg.l2 + leg.l3 * leg.l3, 2.0 * leg.l2 * leg.l3


def inverse(leg: LegGeometry, paw: np.ndarray, knee: int | np.ndarray | None = None) -> np.ndarray:
    """Joint angles (..., 3) rad that put the paw at `paw` (..., 3) m, leg frame.

    `knee` = +1 or -1 picks one of the two solutions every reachable point has (the sign of θ3);
    by default the leg's walking branch. Raises `UnreachableError` naming the leg, the first
    unreachable point and the reachable range.
    """
    paw = np.asarray(paw, dtype=float)
    if not np.isfinite(paw).all():
        raise ValueError(f"leg {leg.name}: paw position must be finite, got {paw.tolist()}")
    angles, reachable = solve(leg, paw, knee)
    if not reachable.all():
        index = tuple(np.argwhere(~reachable)[0])
        raise UnreachableError(_leg_name(leg, index), paw[index], _why_unreachable(leg, paw, index))
    return angles


def within_limits(leg: LegGeometry, angles: np.ndarray) -> np.ndarray:
    """True (...) where all three angles (..., 3) lie inside the leg's joint ranges."""
    angles = np.asarray(angles, dtype=float)
    return np.all((angles >= leg.lower) & (angles <= leg.upper), axis=-1)


def jacobian(leg: LegGeometry, angles: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """∂paw/∂angles (..., 3, 3): row i is the paw coordinate, column j the joint.

    Central differences of `forward`, accurate to ~1e-10 m/rad; batched like `forward`.
    """
    angles = np.asarray(angles, dtype=float)
    offsets = np.eye(3) * step
    plus = forward(_broadcast_leg(leg), angles[..., None, :] + offsets)
    minus = forward(_broadcast_leg(leg), angles[..., None, :] - offsets)
    # (..., joint, coordinate) -> (..., coordinate, joint)
    return np.swapaxes((plus - minus) / (2 * step), -1, -2)


def _broadcast_leg(leg: LegGeometry) -> LegGeometry:
    """The leg with its per-leg arrays given a trailing axis, for (..., n, 3, 3) evaluations."""
    if not isinstance(leg, LegSet):
        return leg
    return _Expanded(leg.name, leg.chain, leg.l1[:, None], leg.l2[:, None], leg.l3[:, None])


@dataclass(frozen=True)
class _Expanded:
    name: tuple[str, ...]
    chain: Chain
    l1: np.ndarray
    l2: np.ndarray
    l3: np.ndarray


def _leg_name(leg: LegGeometry, index: tuple[int, ...]) -> str:
    if isinstance(leg.name, str):
        return leg.name
    return leg.name[index[-1]] if index else ",".join(leg.name)


def _leg_value(value: float | np.ndarray, index: tuple[int, ...]) -> float:
    value = np.asarray(value, dtype=float)
    return float(value[index[-1]] if value.ndim and index else value)


def _why_unreachable(leg: LegGeometry, paw: np.ndarray, index: tuple[int, ...]) -> str:
    l1, l2, l3 = (_leg_value(value, index) for value in (leg.l1, leg.l2, leg.l3))
    x, y, z = paw[index]
    shortest, longest = abs(l2 - l3), l2 + l3
    if leg.chain is Chain.ROTATOR_ABDUCTOR_KNEE:
        distance = float(np.sqrt(x * x + (y - l1) ** 2 + z * z))
        if not shortest - 1e-12 <= distance <= longest + 1e-12:
            return (
                f"its distance from (0, {l1:.4f}, 0) is {distance:.4f} m; "
                f"reachable distances are {shortest:.4f} to {longest:.4f} m"
            )
        cos3 = (distance**2 - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        lateral = l2 + l3 * cos3
        return (
            f"its sideways offset |y - l1| = {abs(y - l1):.4f} m exceeds {abs(lateral):.4f} m, "
            f"the most the abductor can reach at distance {distance:.4f} m "
            f"(reachable distances {shortest:.4f} to {longest:.4f} m)"
        )
    lateral2 = y * y + z * z
    if lateral2 < l1 * l1:
        return (
            f"its distance from the abduction axis is {np.sqrt(lateral2):.4f} m, "
            f"less than the hip offset l1 = {l1:.4f} m"
        )
    distance = float(np.sqrt(x * x + lateral2 - l1 * l1))
    return (
        f"its distance from the hip is {distance:.4f} m; "
        f"reachable distances are {shortest:.4f} to {longest:.4f} m"
    )
