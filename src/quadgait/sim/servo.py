"""How is a simulated servo built? A DC motor behind its gear, a digital PD on the error, and
the command pipeline that feeds it.

The motor. A DC motor's torque at the joint is τs·(d − q̇/ω0): τs the stall torque at full
drive, ω0 the no-load speed, d ∈ [−1, 1] the drive (the PWM duty cycle, the share of the supply
voltage applied). The back-EMF term −τs·q̇/ω0 makes the torque fall linearly to zero at the
no-load speed when driving, and the current limit (here the stall torque) bounds it when braking
too: τ = clip(τs·(d − q̇/ω0), −τs, τs).

The controller. The drive is a PD on the error e = q* − q, in shares of full drive:
d = clip(kp·e + kd·(q̇* − q̇), −1, 1), kp per radian, kd per rad/s. Because the gains are
shares, a stronger or weaker motor (τs) changes the torque the servo applies, not how closely it
follows its target: following a target that moves at speed ω, the steady lag is
e = ω/(ω0·kp) whatever τs (the drive that holds speed ω against the back-EMF is ω/ω0). The D
term acts on the error, so a moving target is followed without the lag of damping the joint's
speed towards zero. OPEN-R's joints run such loops (per-joint P, I and D gains and shifts; the
integral term, which acts over seconds on steady loads, is left out here: a gait's loads change
every stride, and without it a servo holds a static load a little less stiffly, the cautious
side).

The pipeline. The motion engine writes each frame's twelve targets; the servo acts on the frame
written `latency` frames earlier (OPEN-R takes joint commands in buffers of four 8 ms frames,
double-buffered, so a frame reaches the servo a few frames after it was computed). Through a
frame the servo's target q* moves linearly from the frame before's to this frame's, reaching it
at the frame's end, and its speed q̇* is the frame's step over its length: the servo follows
the engine's path, not a staircase of 8 ms steps (each of which would kick a stiff servo).

In MuJoCo. Per joint: a position actuator with gain τs·kp and bias −τs·kp·q − τs·kd·q̇, its force
clipped to ±τs (the drive's clip); a second actuator, a damper −(τs/ω0)·q̇ (the back-EMF); and
the joint's actuator force range ±τs clipping their sum (the current limit). The D term on the
error is the one part MuJoCo's actuators cannot express: its target speed enters through the
control, u = q* + (kd/kp)·q̇*, which gives τs·kp·(u − q) − τs·kd·q̇ = τs·(kp·e + kd·(q̇* − q̇)).
`Pipeline` computes those controls, at every physics step; a run's recorded targets, with the
robot file's latency and kd/kp, give them again (`control_at`), so that plain MuJoCo fed the
exported model (`quadgait export mjcf`) and those controls replays a run.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from quadgait.robots import Joint, Servo


def add_servo(
    spec: mujoco.MjSpec,
    hinge: mujoco.MjsJoint,
    joint: Joint,
    figures: Servo,
    torque: float,
    gains: tuple[float, float] = (1.0, 1.0),
) -> None:
    """The joint's servo actuator (named as the joint): drive clipped to ±`torque` (its stall
    torque, N·m), gains `figures.kp`, `figures.kd` scaled by `gains`; the joint's actuator
    force range, ±`torque`, is the current limit. The back-EMF is `add_back_emf`'s."""
    kp, kd = figures.kp * gains[0], figures.kd * gains[1]
    hinge.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
    hinge.actfrcrange = [-torque, torque]
    actuator = spec.add_actuator(
        name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
    )
    actuator.set_to_position(kp=torque * kp, kv=torque * kd)
    actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    actuator.forcerange = [-torque, torque]
    actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    actuator.ctrlrange = [joint.lower, joint.upper]


def add_back_emf(spec: mujoco.MjSpec, joint: Joint, torque: float, no_load_speed: float) -> None:
    """The motor's back-EMF on the joint: a damper −(torque / no_load_speed)·q̇, no control."""
    back_emf = spec.add_actuator(
        name=f"{joint.name}_back_emf", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
    )
    back_emf.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    back_emf.gainprm[0] = 0.0
    back_emf.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    back_emf.biasprm[:3] = [0.0, 0.0, -torque / no_load_speed]


class Pipeline:
    """The command path of N robots' servos: targets in each frame, MuJoCo controls out.

    `latencies` (N,) frames, `leads` (N,) seconds: kd/kp of each robot's servos, by which the
    target's speed moves the control (the D term on the error). `stand` fills the path with a
    pose held still; `push` takes the engine's frame; `controls(rows, fraction)` are the
    controls (len(rows), 12) at that share of the frame about to be stepped.
    """

    def __init__(self, latencies: Sequence[int], leads: Sequence[float], frame: float) -> None:
        self.latencies = np.asarray(latencies, dtype=int)
        if np.any(self.latencies < 0):
            raise ValueError(f"servo latency must be 0 frames or more, got {latencies!r}")
        self.leads = np.asarray(leads, dtype=float)[:, None]
        self.frame = frame
        count = len(self.latencies)
        # history[:, 0] is the newest frame written; the servo goes to history[:, latency]
        self.history = np.zeros((count, int(self.latencies.max(initial=0)) + 2, 12))
        self._rows = np.arange(count)
        self.start = np.zeros((count, 12))
        self.step = np.zeros((count, 12))

    def stand(self, rows: Sequence[int], joints: np.ndarray) -> None:
        rows = list(rows)
        joints = np.asarray(joints, dtype=float)
        self.history[rows] = joints[:, None, :]
        self.start[rows], self.step[rows] = joints, 0.0

    def push(self, targets: np.ndarray) -> None:
        history = self.history
        history[:, 1:] = history[:, :-1]
        history[:, 0] = targets
        self.start = history[self._rows, self.latencies + 1]
        self.step = history[self._rows, self.latencies] - self.start

    def controls(self, rows: np.ndarray | slice, fraction: float) -> np.ndarray:
        """The controls of `rows` at `fraction` (0…1] of the frame: the target on its way from
        the last frame's to this one's, moved by its speed × kd/kp."""
        return control_at(self.start[rows], self.step[rows], fraction, self.leads[rows], self.frame)


def control_at(
    start: np.ndarray, step: np.ndarray, fraction: float, lead: np.ndarray | float, frame: float
) -> np.ndarray:
    """A servo's control `fraction` of the way through a frame whose target moves from
    `start` by `step` (rad): the target there, plus `lead` (kd/kp, s) times its speed."""
    return start + fraction * step + lead * step / frame


def controls_for(
    targets: np.ndarray, latency: int, lead: float, frame: float, substeps: int
) -> np.ndarray:
    """The controls a run's servos acted on at each physics step, from its recorded targets
    (T, 12) (the first row the standing pose): (T − 1, substeps, 12), row t − 1 for the frame
    that ends at row t. What plain MuJoCo needs to replay a run on the exported model."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 12)
    pipeline = Pipeline([latency], [lead], frame)
    pipeline.stand([0], targets[:1])
    controls = np.empty((len(targets) - 1, substeps, 12))
    for index in range(1, len(targets)):
        pipeline.push(targets[index : index + 1])
        for substep in range(substeps):
            controls[index - 1, substep] = pipeline.controls([0], (substep + 1) / substeps)[0]
    return controls
