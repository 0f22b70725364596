"""What would this gait look like, without physics? The kinematic preview.

The joints are at the motion engine's targets; the torso rides at the gait's body height and
pitch along the path the applied walk command integrates to (dead reckoning). It never falls,
and needs no simulator: the studio shows it, and `quadgait.sim.render.preview` records a run
of it.
"""

from __future__ import annotations

import numpy as np

from quadgait.engine import Engine
from quadgait.gait import Gait
from quadgait.odometry import dead_reckoning
from quadgait.posture import quaternion
from quadgait.robots import Robot


class KinematicWalk:
    """The kinematic preview, one motion frame at a time: no physics, never falls.

    The joints are at the engine's targets; the torso rides at the gait's body height and pitch
    along the path the applied walk command integrates to (dead reckoning).
    """

    def __init__(self, robot: Robot, gait: Gait) -> None:
        self.engine = Engine(robot, gait)
        self.odometry = (0.0, 0.0, 0.0)  # x, y, yaw

    def step(self, command: np.ndarray | tuple) -> None:
        engine = self.engine
        engine.step(np.asarray(command, dtype=float))
        self.odometry = dead_reckoning(self.odometry, engine.command, engine.frame)

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Torso (x y z, w x y z) and the twelve joint angles."""
        x, y, yaw = self.odometry
        torso = np.empty(7)
        torso[:3] = [x, y, self.engine.body_height]
        torso[3:] = quaternion(yaw, self.engine.body_pitch)
        return torso, self.engine.targets.copy()
