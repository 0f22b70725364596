"""What does the control loop drive? The robot's body: the MuJoCo simulation, or hardware.

A backend takes the twelve joint targets each motion frame and reports the robot's state. The
control loop (`quadgait.link.robot`) calls, every frame: `write(targets)`, then `advance()`
(the simulation steps its physics through one frame; hardware has nothing to do, time passes
by itself), then `read()`.

To drive a real robot, implement `Backend` — write joint targets; read joint positions, the
IMU and foot contacts — as `HardwareBackend` sketches. No hardware is needed to run or test
quadgait: `SimulatedBackend` is the default.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np

from quadgait.robots import Robot


@dataclass
class BodyState:
    """What a backend reports each frame (SI units; angles in rad).

    ``torso`` is x y z and the quaternion w x y z where the backend knows it (simulation);
    ``joints`` the measured joint positions; ``contacts`` whether each paw (fl, fr, rl, rr)
    touches the floor; ``fallen`` whether the robot lies on the floor; ``speeds`` (rad/s) and
    ``torques`` (N·m, what each servo applies) where the backend measures them.
    """

    joints: np.ndarray
    torso: np.ndarray | None = None
    contacts: np.ndarray = field(default_factory=lambda: np.zeros(4, dtype=bool))
    fallen: bool = False
    speeds: np.ndarray | None = None
    torques: np.ndarray | None = None


class Backend(abc.ABC):
    """The interface a robot body offers the control loop."""

    @abc.abstractmethod
    def start(self, targets: np.ndarray) -> None:
        """Take the first pose (12 joint targets, rad) before the loop starts."""

    @abc.abstractmethod
    def write(self, targets: np.ndarray) -> None:
        """Send this frame's 12 joint targets (rad, in the robot file's joint order)."""

    def advance(self) -> None:  # noqa: B027 - optional: hardware lets time pass by itself
        """Let one motion frame pass (the simulation steps its physics; hardware: nothing)."""

    @abc.abstractmethod
    def read(self) -> BodyState:
        """The robot's state after this frame."""

    def reset(self, targets: np.ndarray) -> None:
        """Put the robot back on its feet in this pose (the simulation can; hardware can't)."""
        raise NotImplementedError("this robot cannot reset itself; stand it up by hand")

    def close(self) -> None:  # noqa: B027 - optional: not every backend holds resources
        """Release the hardware or the simulation."""


class SimulatedBackend(Backend):
    """The MuJoCo model of the robot (`quadgait.sim.model`), stepped one frame at a time."""

    def __init__(self, robot: Robot, frame: float, body_height: float, pitch: float) -> None:
        import mujoco

        from quadgait.sim.model import SERVO_COUNT, compile_model, joint_torque
        from quadgait.sim.run import has_fallen, load_threshold

        self._mujoco = mujoco
        self.robot = robot
        self.model = compile_model(robot)
        self.data = mujoco.MjData(self.model)
        self.substeps = round(frame / self.model.opt.timestep)
        self._height = body_height
        self._pitch = pitch
        self._paws = [self.model.site(f"{name}_paw").id for name in robot.legs]
        self._has_fallen = has_fallen
        self._load = load_threshold(robot)
        self._servos = SERVO_COUNT
        self._joint_torque = joint_torque

    def start(self, targets: np.ndarray) -> None:
        self.reset(targets)

    def reset(self, targets: np.ndarray) -> None:
        from quadgait.sim.run import stand

        mujoco, data = self._mujoco, self.data
        mujoco.mj_resetData(self.model, data)
        stand(self.robot, self.model, data, self._pitch, targets)
        data.ctrl[: self._servos] = targets
        mujoco.mj_forward(self.model, data)

    def write(self, targets: np.ndarray) -> None:
        self.data.ctrl[: self._servos] = targets

    def advance(self) -> None:
        self._mujoco.mj_step(self.model, self.data, nstep=self.substeps)

    def read(self) -> BodyState:
        data = self.data
        # After mj_step the actuator forces are still those of the step's start: recompute
        # them (and the sensors) for the state the step ended in, so that each joint's speed
        # and torque belong to one instant.
        self._mujoco.mj_forward(self.model, data)
        torso = data.qpos[:7].copy()
        fallen = bool(self._has_fallen(torso, self._height))
        contacts = data.sensordata[:4] > self._load  # the paws' touch sensors
        speeds = data.qvel[6:].copy()
        torques = self._joint_torque(data).copy()  # the servo and its back-EMF, at the joint
        return BodyState(data.qpos[7:].copy(), torso, contacts, fallen, speeds, torques)


class HardwareBackend(Backend):
    """A sketch of a real robot's backend: fill in the three methods for your servo bus.

    For example, for a Dynamixel- or PCA9685-driven 12-servo robot: `write` converts each
    target to the servo's units (mind each joint's sign and zero offset) and sends them in one
    bus transaction; `read` reads back positions and, where the robot has them, the IMU's
    orientation and the foot switches. The control loop calls them every motion frame, so keep
    them well under the frame's 8 ms.
    """

    def start(self, targets: np.ndarray) -> None:
        raise NotImplementedError("HardwareBackend is a sketch: implement start for your robot")

    def write(self, targets: np.ndarray) -> None:
        raise NotImplementedError("HardwareBackend is a sketch: implement write for your robot")

    def read(self) -> BodyState:
        raise NotImplementedError("HardwareBackend is a sketch: implement read for your robot")
