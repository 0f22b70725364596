"""Where has the body gone? Dead reckoning of the walk command (paper §8).

The robot's odometry integrates the walk command it applied (after scaling into the step
limits), frame by frame, through its gait's calibration — the velocity the body really makes
for that command, learned from simulated trials (`quadgait.calibration`, `quadgait calibrate`);
uncalibrated, the command itself. The kinematic preview carries its torso along the same path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from quadgait.calibration import Calibration


def dead_reckoning(
    pose: Sequence[float], command: Sequence[float], seconds: float
) -> tuple[float, float, float]:
    """Where a walk command (vx, vy, wz) held for `seconds` takes a body at pose (x, y, yaw).

    Integrated at the midpoint heading (second order: a 2 s arc in 8 ms steps ends within
    0.2 µm of the exact circle). Used for the robot's odometry (paper §8) and the kinematic
    preview.
    """
    vx, vy, wz = command
    x, y, yaw = pose
    middle = yaw + 0.5 * wz * seconds
    cos, sin = math.cos(middle), math.sin(middle)
    return (
        x + seconds * (cos * vx - sin * vy),
        y + seconds * (sin * vx + cos * vy),
        yaw + seconds * wz,
    )


class Odometry:
    """The robot's pose (x, y m, yaw rad) in the frame it started in, from the applied walk
    command through its gait's calibration (`quadgait.calibration`), frame by frame."""

    def __init__(self, calibration: Calibration | None = None) -> None:
        self.calibration = calibration or Calibration.identity()
        self.pose = (0.0, 0.0, 0.0)

    @property
    def calibration(self) -> Calibration:
        return self._calibration

    @calibration.setter
    def calibration(self, calibration: Calibration) -> None:
        self._calibration = calibration
        self._identity = calibration.is_identity
        self._seen: tuple[tuple[float, ...], tuple[float, float, float]] | None = None

    def step(self, applied: Sequence[float], seconds: float) -> tuple[float, float, float]:
        """Advance by one frame of `seconds` at the applied command; the new pose."""
        command = tuple(float(v) for v in applied)
        if self._identity:
            velocity = command
        elif self._seen is not None and self._seen[0] == command:
            velocity = self._seen[1]  # the command held: its velocity is known (a kernel's
            # model costs tens of µs to evaluate)
        else:
            velocity = tuple(float(v) for v in self._calibration.velocity(np.asarray(command)))
            self._seen = (command, velocity)
        self.pose = dead_reckoning(self.pose, velocity, seconds)
        return self.pose

    def reset(self) -> None:
        self.pose = (0.0, 0.0, 0.0)
