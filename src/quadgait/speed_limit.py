"""How fast could this robot walk at all? The physical limit of its speed, from its servos.

A walking body moves as fast as its stance paws move backward beneath it; the swing paws must
come forward again in the rest of the period. Both paw speeds need joint speeds, through each
leg's Jacobian, and the servos bound those:

* a stance leg carries load. In a trot two paws carry the robot (β ≥ 0.5), each about half
  its weight, so each joint holds a static torque τ = Jᵀ F and can turn at most at
  ω0 (1 − |τ| / τs) on its torque–speed curve (ω0 the no-load speed, τs the stall torque);
* a swing leg carries none, so its joints may reach ω0, and at β ≥ 0.5 its paw comes back at
  least as fast as the stance paw went (β / (1 − β) times: 1 at β = 0.5).

For a posture (body heights, foot positions) the limit is the least over the legs and the
stroke of what both phases allow: stance at the loaded curve, swing unloaded at the speed
β / (1 − β) · v, taken at β = 0.5, where that ratio is smallest. A stroke's limit is the least
over its points, and its stance passes through its centre, so the limit at the centre bounds
the whole stroke. `physical_limit` searches postures within the robot's gait limits (a grid,
then narrowing random search) for the largest such bound: a trot faster than it would need a
posture better than any the search found. Lift, accelerations, dynamics and the engine's rate
limit on the targets (the recommended joint speeds) only lower what is reachable.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadgait import kinematics
from quadgait.command import DIRECTIONS, unit_command
from quadgait.gait_arrays import GaitArrays
from quadgait.posture import Posture
from quadgait.robots import Robot

GRAVITY = 9.81


@dataclass(frozen=True)
class Limit:
    """The physical limit along a direction: `speed` (m/s, or rad/s for turning) and the best
    posture found for it (front and back heights, front and back foot positions)."""

    direction: str
    speed: float
    front_height: float
    back_height: float
    front_foot: tuple[float, float]
    back_foot: tuple[float, float]
    recommended_speed: float
    """The same bound with the recommended joint speeds (what the engine's targets respect)
    instead of the loaded torque–speed curve."""


def stance_speed_limit(
    robot: Robot, gaits: GaitArrays, direction: str | Sequence[float] = "forward"
) -> np.ndarray:
    """The physical limit of walking speed at each gait's posture (N,), m/s (or rad/s).

    In stance a paw moves against the body's motion; through the leg's Jacobian that paw speed
    needs joint speeds, and the recommended joint speed limits bound it. This is the largest
    speed along `direction` (a name from `quadgait.command.DIRECTIONS` or a unit command) for
    which every leg, at its stroke centre, needs no joint faster than its limit. Swing, reach
    and dynamics are left out: no gait can walk faster than this, whatever its stroke.
    """
    legs, _, rates, _ = _stance_rates(robot, gaits.posture, unit_command(direction))
    return (legs.max_speed / np.maximum(rates, 1e-12)).min(axis=(-1, -2))


def posture_limits(
    robot: Robot, posture: Posture, direction: Sequence[float], use_recommended: bool = False
) -> np.ndarray:
    """The speed limit (N,) at each of N postures along a unit command; 0 where unreachable."""
    legs, jacobian, rates, inside = _stance_rates(robot, posture, direction)
    if use_recommended:
        stance_speed = swing_speed = np.broadcast_to(legs.max_speed, rates.shape)
    else:
        no_load = np.array([[j.no_load_speed for j in leg.joints] for leg in robot.legs.values()])
        stall = np.array([[j.max_torque for j in leg.joints] for leg in robot.legs.values()])
        # Half the weight on each stance paw, pushing up: the joints hold τ = Jᵀ F.
        force = np.zeros(posture.neutral.shape)
        force[..., 2] = 0.5 * robot.total_mass * GRAVITY
        force_leg = posture.leg_frame_direction(force)
        torque = np.abs((np.swapaxes(jacobian, -1, -2) @ force_leg[..., None])[..., 0])
        stance_speed = no_load * np.clip(1.0 - torque / stall, 0.0, 1.0)
        swing_speed = np.broadcast_to(no_load, rates.shape)
    safe = np.maximum(rates, 1e-12)
    stance = (stance_speed / safe).min(axis=-1)  # (N, 4)
    swing = (swing_speed / safe).min(axis=-1)  # at β = 0.5 the swing paw is as fast
    limit = np.minimum(stance, swing).min(axis=-1)
    return np.where(inside.all(axis=-1), limit, 0.0)


def _stance_rates(
    robot: Robot, posture: Posture, direction: Sequence[float]
) -> tuple[kinematics.LegSet, np.ndarray, np.ndarray, np.ndarray]:
    """The one measurement behind both limits, at each stroke centre of N postures: the legs,
    their Jacobians (N, 4, 3, 3), the joint speeds (N, 4, 3) rad/s a unit command needs in
    stance, and (N, 4) whether the centre is reachable, in range and not singular."""
    unit = np.asarray(direction, dtype=float)
    legs = kinematics.LegSet.of(list(robot.legs.values()))
    centres = posture.neutral  # (N, 4, 3), level frame, on the floor
    angles, reachable = kinematics.solve(legs, posture.leg_frame(centres))
    inside = kinematics.within_limits(legs, angles) & reachable  # (N, 4)
    jacobian = kinematics.jacobian(legs, angles)  # (N, 4, 3, 3) leg frame per joint
    # A singular leg (stretched straight) cannot move its paw along some direction at all.
    singular = np.abs(np.linalg.det(jacobian)) < 1e-12
    inside &= ~singular
    jacobian = np.where(singular[..., None, None], np.eye(3), jacobian)
    # The paw's velocity relative to the body for a unit command: −(v + ω × r), horizontal.
    velocity = np.zeros(centres.shape)
    velocity[..., 0] = -(unit[0] - unit[2] * centres[..., 1])
    velocity[..., 1] = -(unit[1] + unit[2] * centres[..., 0])
    in_leg = posture.leg_frame_direction(velocity)
    rates = np.abs(np.linalg.solve(jacobian, in_leg[..., None])[..., 0])  # rad/s per unit
    return legs, jacobian, rates, inside


def physical_limit(
    robot: Robot, direction: str = "forward", samples: int = 7, seed: int = 0
) -> Limit:
    """The best limit over postures within the robot's gait limits: a grid of `samples` values
    per coordinate, then rounds of random search around the best found, each narrower."""
    unit = DIRECTIONS[direction]  # a name only; KeyError for an unknown one
    low, high = robot.gait_limits.height
    reach = float(np.mean([leg.l2 + leg.l3 for leg in robot.legs.values()]))
    lower = np.array([low, low, -0.4 * reach, -0.05 * reach, -0.4 * reach, -0.05 * reach])
    upper = np.array([high, high, 0.4 * reach, 0.4 * reach, 0.4 * reach, 0.4 * reach])
    axes = [np.linspace(a, b, samples) for a, b in zip(lower, upper, strict=True)]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(6, -1).T  # (M, 6)

    def limits(points: np.ndarray, recommended: bool = False) -> np.ndarray:
        posture = Posture.of(robot, points[:, 0], points[:, 1], points[:, 2:4], points[:, 4:6])
        return posture_limits(robot, posture, unit, use_recommended=recommended)

    best = grid[int(np.argmax(limits(grid)))]
    best_speed = float(limits(best[None])[0])
    rng = np.random.default_rng(seed)
    scale = (upper - lower) / samples
    for _ in range(8):
        points = np.clip(best + rng.normal(size=(2000, 6)) * scale, lower, upper)
        found = limits(points)
        if found.max() > best_speed:
            best, best_speed = points[int(np.argmax(found))], float(found.max())
        scale = scale * 0.6
    recommended = max(float(limits(grid, recommended=True).max()), 0.0)
    return Limit(
        direction=direction,
        speed=best_speed,
        front_height=float(best[0]),
        back_height=float(best[1]),
        front_foot=(float(best[2]), float(best[3])),
        back_foot=(float(best[4]), float(best[5])),
        recommended_speed=recommended,
    )
