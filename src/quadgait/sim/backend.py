"""What does the robot link drive when there is no robot? One simulated body, as a `Backend`.

`SimulatedBackend` is one `SimulatedBodies` robot behind the control loop's interface
(`quadgait.backend`): the same model, standing pose, physics stepping and samples as
`quadgait walk`, so that the link's figures and `walk`'s agree (a test runs both). Its state
each frame: the joints, the torso pose, which paws bear load, whether it fell
(`quadgait.measure.has_fallen`), the joint speeds and torques at the frame's last physics
step, and the servos' controls at each of its physics steps.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadgait import measure
from quadgait.backend import Backend, BodyState
from quadgait.robots import Robot
from quadgait.sim.body import SimulatedBodies
from quadgait.sim.model import Variation
from quadgait.sim.recording import variation_settings


class SimulatedBackend(Backend):
    """The MuJoCo model of the robot (`quadgait.sim.model`), stepped one motion frame at a time.

    `variation` makes it one of the robot's varied siblings (servo strengths, mass, floor,
    physics time step); `frame` is the motion frame (s, the robot file's by default).
    """

    def __init__(
        self, robot: Robot, variation: Variation | None = None, frame: float | None = None
    ) -> None:
        self.robot = robot
        self.variation = variation or Variation()
        self.body = SimulatedBodies(robot, [self.variation], frame, threads=1)
        self.model = self.body.models[0]
        self._load = measure.load_threshold(robot)
        self._controls: list[np.ndarray] = []  # the last frame's, one row per physics step

    def start(self, targets: np.ndarray) -> None:
        self.reset(targets)

    def reset(self, targets: np.ndarray) -> None:
        self.body.stand(np.asarray(targets)[None])
        self._controls = []

    def write(self, targets: np.ndarray) -> None:
        self.body.write(np.asarray(targets)[None])

    def advance(self) -> None:
        controls = self._controls = []
        self.body.step(lambda substep, k, ids: controls.append(self.body.controls[0].copy()))

    def read(self) -> BodyState:
        body = self.body
        torso = body.torso[0].copy()
        return BodyState(
            joints=body.joints[0].copy(),
            torso=torso,
            contacts=body.touch[0, :4] > self._load,
            fallen=bool(measure.has_fallen(torso, body.stand_height[0])),
            speeds=body.joint_speeds[0].copy(),
            torques=body.joint_torques[0].copy(),
            controls=np.array(self._controls) if self._controls else None,
        )

    def recording_settings(self) -> dict[str, Any]:
        """The physics a replay needs: time step, floor friction, variation."""
        variation = self.variation
        return {
            "source": "simulated robot",
            "timestep": variation.timestep,
            "floor_friction": variation.floor_friction
            if variation.floor_friction is not None
            else self.robot.paw_friction,
            "variation": variation_settings(variation),
        }
