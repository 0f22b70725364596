"""What is a simulated robot's body? N MuJoCo robots that stand, step and report their state.

`SimulatedBodies` holds N robots — each its own `Variation` (servo strengths, mass, floor,
physics time step) — on one `mujoco.batch.Batch`, which steps their physics on a thread pool.
`quadgait walk` and the tuner run many at once (`quadgait.sim.run`); the robot link's simulated
backend is one of them (`quadgait.sim.backend`). Either way the body is the same: the same
standing pose, the same stepping, the same samples.

Each motion frame `step` advances every robot one physics step at a time (a 1 ms robot 8 times
per 8 ms frame, a 2 ms one 4 times), calling back after each step, so that joint speeds,
torques and paw contacts can be sampled at every physics step. A sample belongs to one instant,
the step's start: the torque each servo applied through the step was computed from the joint
speeds there (MuJoCo's outputs after a step describe the state it started from).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import mujoco
import mujoco.batch
import numpy as np

from quadgait.robots import Robot
from quadgait.sim.floor import Floor
from quadgait.sim.model import SERVO_COUNT, Variation, compile_model
from quadgait.sim.servo import Pipeline

StepSample = Callable[[int, int, np.ndarray], None]
"""Called after each physics step with (substep, group's steps per frame, the group's rows)."""


class SimulatedBodies:
    """N simulated robots: `stand`, then each frame `write` the targets and `step`.

    The views `torso` (N, 7: x y z, quaternion w x y z) and `joints` (N, 12) hold the state
    after the last physics step; `joint_speeds` (N, 12, rad/s), `joint_torques` (N, 12: the
    torque each servo applied at its joint, N·m, its actuator and back-EMF together, bounded
    by the stall torque), `touch` (N, 4: the paws' touch sensors, N) and `paws` (N, 4, 3: the
    paw spheres' centres) hold the last physics step's sample: the instant it started from.
    """

    def __init__(
        self,
        robot: Robot,
        variations: Sequence[Variation],
        frame: float | None = None,
        threads: int = 0,
    ) -> None:
        self.robot = robot
        self.frame = float(frame if frame is not None else robot.motion_frame)
        self.count = len(variations)
        self.substeps = np.array([_substeps(self.frame, v.timestep) for v in variations])
        # One MjData layout for the batch: every floor holds as many geoms as the most tiled.
        geoms = max((v.floor or Floor()).geoms for v in variations)
        # Robots alike share one compiled model (the batch only reads its models). A search's
        # batch walks every trial and direction on the same robots and floors, and each uneven
        # floor's height field is 23 MB: 576 runs held 12.7 GB, and `tune --robots 3 --jobs 2`
        # was killed for memory on a 23 GB machine.
        compiled: dict[Variation, mujoco.MjModel] = {}
        for variation in variations:
            if variation not in compiled:
                compiled[variation] = compile_model(robot, variation, geoms)
        self.models = [compiled[variation] for variation in variations]
        self.batch = mujoco.batch.Batch(self.models[0], self.count, nthread=threads)
        self.batch.set_models(self.models)
        bind = self.batch.bind
        self._qpos, self._qvel, self._ctrl = bind("qpos"), bind("qvel"), bind("ctrl")
        self._force = bind("qfrc_actuator")
        self._site_xpos, self.touch = bind("site_xpos"), bind("sensordata")
        self._paw_sites = [self.models[0].site(f"{name}_paw").id for name in robot.legs]
        self.pipeline = Pipeline(
            [v.latency_frames(robot) for v in variations],
            [v.lead(robot) for v in variations],
            self.frame,
        )
        self.stand_height = np.zeros(self.count)
        self._speeds = np.zeros((self.count, 12))  # joint speeds at the last step's start
        groups = {k: np.flatnonzero(self.substeps == k) for k in sorted(set(self.substeps))}
        self.groups = {int(k): ids for k, ids in groups.items()}
        """Robots of one physics time step: steps per frame -> their rows."""
        self._schedule = [
            (substep, k, ids)
            for substep in range(max(self.groups))
            for k, ids in self.groups.items()
            if substep < k
        ]

    @property
    def torso(self) -> np.ndarray:
        return self._qpos[:, :7]

    @property
    def joints(self) -> np.ndarray:
        return self._qpos[:, 7:]

    @property
    def joint_speeds(self) -> np.ndarray:
        return self._speeds

    @property
    def joint_torques(self) -> np.ndarray:
        return self._force[:, 6:]

    @property
    def paws(self) -> np.ndarray:
        return self._site_xpos[:, self._paw_sites]

    def stand(self, joints: np.ndarray, rows: Sequence[int] | None = None) -> None:
        """Stand robots (all, or `rows`) at the origin, at rest, with these joint angles (N or
        len(rows), 12) and their servos holding them: the torso pitched so that the lowest
        front and rear paws are level, and the lowest paw on the floor."""
        rows = list(range(self.count)) if rows is None else list(rows)
        joints = np.asarray(joints, dtype=float).reshape(len(rows), 12)
        self.batch.reset(rows, stage=mujoco.mjtStage.mjSTAGE_NONE)  # time, velocities: zero
        for row, angles in zip(rows, joints, strict=True):
            data = mujoco.MjData(self.models[row])
            _stand(self.robot, self.models[row], data, angles)
            self._qpos[row] = data.qpos
            self._ctrl[row, :SERVO_COUNT] = angles
            self.stand_height[row] = data.qpos[2]
            self._speeds[row] = 0.0
        self.pipeline.stand(rows, joints)
        self.batch.forward(rows)

    def write(self, targets: np.ndarray) -> None:
        """Every robot's 12 joint targets (N, 12), rad, for the frame about to be stepped:
        through the servos' command pipeline (`servo.Pipeline`: latency, the target's speed)."""
        self.pipeline.push(targets)

    @property
    def controls(self) -> np.ndarray:
        """(N, 12) the servos' controls at the last physics step, as MuJoCo's `ctrl` holds them."""
        return self._ctrl[:, :SERVO_COUNT]

    def step(self, sample: StepSample | None = None) -> None:
        """One motion frame of physics, one physics step at a time; `sample` after each."""
        for substep, k, ids in self._schedule:
            self._ctrl[ids, :SERVO_COUNT] = self.pipeline.controls(ids, (substep + 1) / k)
            self._speeds[ids] = self._qvel[ids, 6:]
            self.batch.step(ids, nstep=1)
            if sample is not None:
                sample(substep, k, ids)


def _substeps(frame: float, timestep: float) -> int:
    ratio = frame / timestep
    if abs(ratio - round(ratio)) > 1e-9:
        raise ValueError(f"the physics time step {timestep} s must divide the {frame} s frame")
    return round(ratio)


def _stand(robot: Robot, model: mujoco.MjModel, data: mujoco.MjData, joints: np.ndarray) -> None:
    """Pose `data` at the origin with these joint angles, its lowest front and rear paws level
    and the lowest paw resting on the floor."""
    data.qpos[:] = 0
    data.qpos[3] = 1.0
    data.qpos[7:] = joints
    mujoco.mj_kinematics(model, data)
    paws = np.array([data.site(f"{name}_paw").xpos for name in robot.legs])
    front, rear = paws[[0, 1]], paws[[2, 3]]  # fl fr | rl rr, body frame at zero pitch
    low_front, low_rear = front[np.argmin(front[:, 2])], rear[np.argmin(rear[:, 2])]
    # Pitch about +y (REP-103) takes z to z cos p - x sin p: equal for both paws when
    # tan p = (z_front - z_rear) / (x_front - x_rear).
    pitch = np.arctan2(low_front[2] - low_rear[2], low_front[0] - low_rear[0])
    data.qpos[3:7] = [np.cos(pitch / 2), 0, np.sin(pitch / 2), 0]
    mujoco.mj_kinematics(model, data)
    lowest = min(data.site(f"{name}_paw").xpos[2] for name in robot.legs)
    data.qpos[2] = robot.paw_radius - lowest + 1e-4
