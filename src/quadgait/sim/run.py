"""How does a gait really walk? Runs of the simulated robot, and what is measured on its body.

`walk_batch` runs N simulated robots at once — each its own gait, command and `Variation` —
with the batched motion engine computing every robot's frame in one call and
`mujoco.batch.Batch` stepping the physics on a thread pool. `walk` is one such run. Every
figure is measured on the simulated torso after a settling time, never computed from the
command:

* vx, vy (m/s) and wz (rad/s): the torso's mean velocity in its own heading frame;
* distance (m), heading drift (rad, measured yaw change less the commanded one);
* roll and pitch (rad, RMS and largest magnitude), whether it fell;
* foot slip: mean horizontal speed of paws bearing load — their touch sensors reading over 5% of
  the robot's weight (m/s); sinking: how deep loaded paws press into the floor (m, the soft
  contact's penetration, which speed figures depend on);
* swing contact: the share of swing time (the engine's phase says the leg swings) during which
  the paw touches the floor — its touch sensor reads over 1% of the robot's weight;
* joint speeds (99th percentile of |q̇|, rad/s) and the torque at the joints (99th percentile of
  |τ|, N·m, the servo and its back-EMF together: `model.joint_torque`), each against its limit
  from the robot file, and the share of samples with a joint past its no-load speed or its stall
  torque.

Joint speeds, torques and swing contacts are sampled at every physics step, not once a frame:
a search would otherwise find what happens between samples. (Each sample holds the speed at
the step's end and the torque applied through the step.)

A robot has fallen when its torso drops below 40% of the gait's body height or tilts past 60°.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import mujoco
import mujoco.batch
import numpy as np

from quadgait.engine import BatchEngine
from quadgait.gait import Gait
from quadgait.posture import yaw_roll_pitch
from quadgait.robots import Robot
from quadgait.sim.model import SERVO_COUNT, Variation, compile_model

FELL_HEIGHT = 0.4
"""Fallen: torso centre below this fraction of the gait's body height."""
FELL_TILT = np.radians(60.0)
"""Fallen: roll or pitch beyond this."""


@dataclass
class WalkResult:
    """What one run measured on the simulated robot (SI units; angles in rad)."""

    vx: float
    vy: float
    wz: float
    distance: float
    heading_drift: float
    roll_rms: float
    roll_max: float
    pitch_rms: float
    pitch_max: float
    fell: bool
    fell_at: float | None
    slip: float
    sinking: float
    joint_speed_p99: list[float]
    joint_speed_limit: list[float]
    joint_speed_over_limit: float
    torque_p99: list[float]
    torque_limit: list[float]
    swing_contact: float
    over_no_load_speed: float
    over_stall_torque: float
    commanded: list[float]
    applied: list[float]
    seconds: float
    settle: float
    timestep: float
    floor_friction: float

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class Recording:
    """Time series of one run: time (T,), torso pose (T, 7: x y z, quaternion w x y z),
    joint positions and joint targets (T, 12), and the physics settings it ran with (time step,
    s; floor friction), so that a replay can use the same."""

    time: np.ndarray
    torso: np.ndarray
    joints: np.ndarray
    targets: np.ndarray
    timestep: float | None = None
    floor_friction: float | None = None

    def save(self, path: str | os.PathLike[str], joint_names: Sequence[str]) -> None:
        """Write an .npz atomically (temporary file, then rename)."""
        path = os.fspath(path)
        temporary = f"{path}.partial.npz"
        np.savez_compressed(
            temporary,
            time=self.time,
            torso=self.torso,
            joints=self.joints,
            targets=self.targets,
            joint_names=np.array(joint_names),
            timestep=np.nan if self.timestep is None else self.timestep,
            floor_friction=np.nan if self.floor_friction is None else self.floor_friction,
        )
        os.replace(temporary, path)


def walk(
    robot: Robot,
    gait: Gait,
    command: Sequence[float] = (0.0, 0.0, 0.0),
    seconds: float = 5.0,
    settle: float = 1.0,
    variation: Variation | None = None,
    record: bool = False,
) -> tuple[WalkResult, Recording | None]:
    """Run one simulated robot; return what was measured (and the recording if asked)."""
    results, recordings = walk_batch(
        robot, [gait], [command], seconds, settle, [variation or Variation()], record
    )
    return results[0], (recordings[0] if recordings else None)


def walk_batch(
    robot: Robot,
    gaits: Sequence[Gait],
    commands: Sequence[Sequence[float]],
    seconds: float = 5.0,
    settle: float = 1.0,
    variations: Sequence[Variation] | None = None,
    record: bool = False,
    threads: int = 0,
) -> tuple[list[WalkResult], list[Recording]]:
    """Run N simulated robots at once; N results (and recordings), identical to N single runs.

    `threads`: the physics thread pool's size (0: all CPUs). The command ramps up over the
    first half of the settling time; measurements cover the time after settling.
    """
    count = len(gaits)
    variations = list(variations) if variations is not None else [Variation()] * count
    commands = np.asarray(commands, dtype=float).reshape(count, 3)
    if len(variations) != count:
        raise ValueError(f"need {count} variations, got {len(variations)}")
    if not 0 <= settle < seconds:
        raise ValueError(f"settle ({settle}) must lie in [0, seconds = {seconds})")
    engine = BatchEngine(robot, gaits)
    frame = engine.frame
    substeps = []
    for variation in variations:
        ratio = frame / variation.timestep
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f"the physics time step {variation.timestep} s must divide the "
                f"{frame} s motion frame"
            )
        substeps.append(round(ratio))
    models = [compile_model(robot, variation) for variation in variations]
    batch = mujoco.batch.Batch(models[0], count, nthread=threads)
    batch.set_models(models)
    qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
    joint_force = batch.bind("qfrc_actuator")  # torque at each joint (`model.joint_torque`)
    site_xpos = batch.bind("site_xpos")
    touch = batch.bind("sensordata")  # the four paws' touch sensors, N
    place_on_floor(robot, models[0], engine, qpos)
    batch.forward()

    paw_sites = [models[0].site(f"{name}_paw").id for name in robot.legs]
    frames = round(seconds / frame)
    settle_frames = round(settle / frame)
    ramp_frames = max(1, settle_frames // 2)
    height = engine.gaits.posture.height
    steps = _PhysicsSamples(np.array(substeps), frames, settle_frames)

    torso = np.empty((frames + 1, count, 7))
    joints = np.empty((frames + 1, count, 12))
    targets_log = np.empty((frames + 1, count, 12))
    paws = np.empty((frames + 1, count, 4, 3))
    loads = np.zeros((frames + 1, count, 4))
    torso[0], joints[0], targets_log[0] = qpos[:, :7], qpos[:, 7:], engine.targets
    paws[0] = site_xpos[:, paw_sites]
    for index in range(frames):
        ramp = min(1.0, (index + 1) / ramp_frames)
        targets = engine.step(commands * ramp)
        ctrl[:, :SERVO_COUNT] = targets
        swinging = ~engine.stance
        for substep, group, ids in steps.schedule:
            batch.step(ids, nstep=1)
            steps.record(index, substep, group, qvel[ids, 6:], joint_force[ids, 6:], touch[ids])
        steps.record_swing(index, swinging)
        torso[index + 1] = qpos[:, :7]
        joints[index + 1] = qpos[:, 7:]
        targets_log[index + 1] = targets
        paws[index + 1] = site_xpos[:, paw_sites]
        loads[index + 1] = touch

    limits = robot.joint_array("max_speed").reshape(12)
    no_load = robot.joint_array("no_load_speed").reshape(12)
    torque_limits = robot.joint_array("max_torque").reshape(12)
    contact = contact_threshold(robot)
    results = [
        _measure(
            torso[:, row],
            steps.speeds(row),
            steps.torques(row),
            steps.swing_contact(row, contact),
            paws[:, row] - np.array([0.0, 0.0, robot.paw_radius]),
            loads[:, row] > load_threshold(robot),
            frame,
            settle_frames,
            float(height[row]),
            commands[row],
            engine.command[row],
            limits,
            no_load * variations[row].no_load_speed_scale,
            torque_limits * variations[row].strengths(),
            seconds,
            settle,
            variations[row].timestep,
            variations[row].floor_friction or robot.paw_friction,
        )
        for row in range(count)
    ]
    recordings = []
    if record:
        time = np.arange(frames + 1) * frame
        recordings = [
            Recording(
                time,
                torso[:, row],
                joints[:, row],
                targets_log[:, row],
                variations[row].timestep,
                variations[row].floor_friction or robot.paw_friction,
            )
            for row in range(count)
        ]
    return results, recordings


class _PhysicsSamples:
    """Joint speeds, joint torques and swing contacts at every physics step of a batch run.

    Robots of one physics time step form a group; each motion frame, `schedule` steps each group
    one physics step at a time (a 1 ms robot 8 times, a 2 ms one 4 times per 8 ms frame), and
    `record` keeps what the step left.
    """

    def __init__(self, substeps: np.ndarray, frames: int, settle_frames: int) -> None:
        self.settle = settle_frames
        self.groups = {k: np.flatnonzero(substeps == k) for k in sorted(set(substeps.tolist()))}
        self.schedule = [
            (substep, k, ids)
            for substep in range(max(self.groups))
            for k, ids in self.groups.items()
            if substep < k
        ]
        self.where = {}  # robot row -> (group size k, column in the group)
        self._speed, self._torque, self._contact, self._swing = {}, {}, {}, {}
        for k, ids in self.groups.items():
            n = len(ids)
            self._speed[k] = np.empty((frames, k, n, 12), dtype=np.float32)
            self._torque[k] = np.empty((frames, k, n, 12), dtype=np.float32)
            self._contact[k] = np.zeros((frames, k, n, 4), dtype=np.float32)
            self._swing[k] = np.zeros((frames, n, 4), dtype=bool)
            for column, row in enumerate(ids):
                self.where[int(row)] = (k, column)

    def record(self, frame, substep, group, speeds, torques, touch) -> None:
        """What physics step `substep` of `frame` left for the robots of `group`."""
        self._speed[group][frame, substep] = speeds
        self._torque[group][frame, substep] = torques
        self._contact[group][frame, substep] = touch

    def record_swing(self, frame: int, swinging: np.ndarray) -> None:
        """(N, 4) which legs the engine swings this frame."""
        for k, ids in self.groups.items():
            self._swing[k][frame] = swinging[ids]

    def _column(self, table: dict, row: int) -> np.ndarray:
        k, column = self.where[row]
        return table[k][self.settle :, :, column]

    def speeds(self, row: int) -> np.ndarray:
        """(samples, 12) joint speeds after settling, rad/s."""
        return self._column(self._speed, row).reshape(-1, 12)

    def torques(self, row: int) -> np.ndarray:
        """(samples, 12) torques at the joints after settling, N·m."""
        return self._column(self._torque, row).reshape(-1, 12)

    def swing_contact(self, row: int, threshold: float) -> float:
        """Share of swing samples (leg × physics step) whose paw touches the floor."""
        k, column = self.where[row]
        swing = self._swing[k][self.settle :, column]  # (frames, 4)
        touching = self._contact[k][self.settle :, :, column] > threshold  # (frames, k, 4)
        swing_samples = swing.sum() * k
        if swing_samples == 0:
            return 0.0
        return float((touching & swing[:, None, :]).sum() / swing_samples)


def place_on_floor(robot: Robot, model: mujoco.MjModel, engine: BatchEngine, qpos) -> None:
    """Torso pitched as the gait says, joints at the engine's first targets, paws on the floor."""
    data = mujoco.MjData(model)
    for row in range(qpos.shape[0]):
        stand(robot, model, data, engine.gaits.posture.pitch[row], engine.targets[row])
        qpos[row] = data.qpos


def stand(robot: Robot, model, data, pitch: float, joints: np.ndarray) -> None:
    """Pose `data` at the origin: torso pitched, these joint angles, lowest paw on the floor."""
    data.qpos[:] = 0
    data.qpos[3:7] = [np.cos(pitch / 2), 0, np.sin(pitch / 2), 0]
    data.qpos[7:] = joints
    mujoco.mj_kinematics(model, data)
    lowest = min(data.site(f"{name}_paw").xpos[2] for name in robot.legs)
    data.qpos[2] = robot.paw_radius - lowest + 1e-4


def has_fallen(torso: np.ndarray, height: float) -> np.ndarray:
    """Whether a torso pose (..., 7) lies fallen: below FELL_HEIGHT × the gait's body height,
    or rolled or pitched past FELL_TILT."""
    _, roll, pitch = yaw_roll_pitch(torso[..., 3:7])
    return (
        (torso[..., 2] < FELL_HEIGHT * height)
        | (np.abs(roll) > FELL_TILT)
        | (np.abs(pitch) > FELL_TILT)
    )


def contact_threshold(robot: Robot) -> float:
    """A paw touches the floor when its touch sensor reads more than 1% of the robot's weight, N
    (the swing-contact measure: above the contact solver's noise, far below any push)."""
    return 0.01 * robot.total_mass * 9.81


def load_threshold(robot: Robot) -> float:
    """A paw bears load when its touch sensor reads more than 5% of the robot's weight, N."""
    return 0.05 * robot.total_mass * 9.81


def _measure(
    torso: np.ndarray,
    joint_speed: np.ndarray,
    torque: np.ndarray,
    swing_contact: float,
    paws: np.ndarray,
    loaded: np.ndarray,
    frame: float,
    settle_frames: int,
    height: float,
    commanded: np.ndarray,
    applied: np.ndarray,
    speed_limits: np.ndarray,
    no_load_speeds: np.ndarray,
    torque_limits: np.ndarray,
    seconds: float,
    settle: float,
    timestep: float,
    friction: float,
) -> WalkResult:
    yaw, roll, pitch = yaw_roll_pitch(torso[:, 3:7])
    yaw = np.unwrap(yaw)
    fallen = has_fallen(torso, height)
    fell_at = float(np.argmax(fallen) * frame) if fallen.any() else None
    window = slice(settle_frames, None)
    moves = np.diff(torso[window, :2], axis=0)  # world-frame displacement per frame
    heading = yaw[settle_frames:-1]
    cos, sin = np.cos(heading), np.sin(heading)
    forward = cos * moves[:, 0] + sin * moves[:, 1]
    left = -sin * moves[:, 0] + cos * moves[:, 1]
    duration = len(moves) * frame
    turned = yaw[-1] - yaw[settle_frames]
    # Slip: horizontal speed of paws bearing load at both ends of a frame.
    paw_moves = np.linalg.norm(np.diff(paws[window, :, :2], axis=0), axis=-1) / frame
    touching = loaded[settle_frames:-1] & loaded[settle_frames + 1 :]
    slip = float(paw_moves[touching].mean()) if touching.any() else 0.0
    # Sinking: how deep loaded paws press into the floor (the soft contact's penetration).
    below = -paws[settle_frames + 1 :, :, 2][loaded[settle_frames + 1 :]]
    sinking = float(np.mean(below)) if below.size else 0.0
    joint_speed, torque = np.abs(joint_speed), np.abs(torque)  # after settling, every step
    speeds = np.percentile(joint_speed, 99, axis=0)
    torques = np.percentile(torque, 99, axis=0)
    return WalkResult(
        vx=float(forward.sum() / duration),
        vy=float(left.sum() / duration),
        wz=float(turned / duration),
        distance=float(np.linalg.norm(torso[-1, :2] - torso[settle_frames, :2])),
        heading_drift=float(turned - applied[2] * duration),
        roll_rms=float(np.sqrt(np.mean(roll[window] ** 2))),
        roll_max=float(np.abs(roll[window]).max()),
        pitch_rms=float(np.sqrt(np.mean(pitch[window] ** 2))),
        pitch_max=float(np.abs(pitch[window]).max()),
        fell=bool(fallen.any()),
        fell_at=fell_at,
        slip=slip,
        sinking=round(sinking, 6),
        joint_speed_p99=speeds.round(4).tolist(),
        joint_speed_limit=speed_limits.tolist(),
        joint_speed_over_limit=float(np.max(speeds / speed_limits)),
        torque_p99=torques.round(4).tolist(),
        torque_limit=torque_limits.tolist(),
        swing_contact=round(swing_contact, 5),
        over_no_load_speed=float(np.mean(np.any(joint_speed > no_load_speeds, axis=1))),
        over_stall_torque=float(np.mean(np.any(torque > torque_limits * (1 + 1e-6), axis=1))),
        commanded=commanded.tolist(),
        applied=np.asarray(applied).round(5).tolist(),
        seconds=seconds,
        settle=settle,
        timestep=timestep,
        floor_friction=friction,
    )


ROBUST_CONDITIONS: tuple[tuple[float, float], ...] = (
    (0.002, 0.8),
    (0.002, 1.0),
    (0.001, 0.8),
    (0.001, 1.0),
)
"""(physics time step s, floor friction) pairs a figure must hold across to count."""


def walk_robust(
    robot: Robot,
    gait: Gait,
    command: Sequence[float],
    seconds: float = 5.0,
    settle: float = 1.0,
    variation: Variation | None = None,
) -> tuple[WalkResult, list[WalkResult]]:
    """The same walk at every `ROBUST_CONDITIONS` pair, in one batch; (worst, all four)."""
    base = variation or Variation()
    variations = [
        dataclasses.replace(base, floor_friction=friction, timestep=timestep)
        for timestep, friction in ROBUST_CONDITIONS
    ]
    count = len(variations)
    results, _ = walk_batch(robot, [gait] * count, [command] * count, seconds, settle, variations)
    return worst(results, command), results


def worst(results: Sequence[WalkResult], command: Sequence[float]) -> WalkResult:
    """One result holding the worst value of each key over several runs of one command.

    Speeds: the least progress in the commanded direction (for a zero command, the largest
    drift); fell: any; angles, slip, joint speeds and torques: the largest.
    """
    command = np.asarray(command, dtype=float)
    picked = dict(results[0].as_dict())
    for index, key in enumerate(("vx", "vy", "wz")):
        values = np.array([getattr(result, key) for result in results])
        sign = np.sign(command[index])
        if sign == 0:
            picked[key] = float(values[np.argmax(np.abs(values))])
        else:
            picked[key] = float(values[np.argmin(values * sign)])
    for key in (
        "roll_rms",
        "roll_max",
        "pitch_rms",
        "pitch_max",
        "slip",
        "sinking",
        "joint_speed_over_limit",
        "swing_contact",
        "over_no_load_speed",
        "over_stall_torque",
    ):
        picked[key] = max(getattr(result, key) for result in results)
    picked["distance"] = min(result.distance for result in results)
    picked["heading_drift"] = max((r.heading_drift for r in results), key=abs)
    picked["fell"] = any(result.fell for result in results)
    falls = [result.fell_at for result in results if result.fell_at is not None]
    picked["fell_at"] = min(falls) if falls else None
    for key in ("joint_speed_p99", "torque_p99"):
        picked[key] = np.max([getattr(result, key) for result in results], axis=0).tolist()
    picked["timestep"] = min(result.timestep for result in results)
    picked["floor_friction"] = min(result.floor_friction for result in results)
    return WalkResult(**picked)
