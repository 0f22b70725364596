"""What does the simulated robot look like to MuJoCo? The model, built from the robot file.

The model is made with `mujoco.MjSpec` from a `quadgait.robots.Robot`, never kept as hand-written
XML: a free torso (box) with the head's mass where the head is, four 3-joint legs whose joint
axes and signs agree with `quadgait.kinematics.forward`, a paw sphere on each leg, and a floor.

Leg frames and MuJoCo: the kinematics' leg frame is the body frame seen through D = diag(±1 for
`mirror_x`, side, 1), a reflection for the right legs. A rotation by θ about axis a in the leg
frame is, in the body frame, a rotation by θ about det(D)·D·a, and an offset v is D·v; so each
hinge gets axis det(D)·D·a and each link offset D·v.

Servos (physical honesty, `quadgait.sim.servo`): each joint's servo is a DC motor behind a
digital PD on the error, with gains as shares of full drive; its torque at the joint is

    τ = clip(τs·(clip(kp·e + kd·ė, −1, 1) − q̇/ω0), −τs, τs),

τs = max_torque·strength the stall torque, ω0 the no-load speed: driving, it falls linearly to
zero at the no-load speed, as in a DC servo (impacts and back-driving cannot spin a joint
arbitrarily fast); braking, it never exceeds the stall torque (the current limit).
`joint_torque` reads τ. The first `SERVO_COUNT` controls are the servos' (their targets, moved
by the target's speed: `servo.Pipeline`); the back-EMF actuators take no control. Targets reach
the servos rate-limited to the recommended joint speeds by the motion engine.

Contacts: only the paws, torso and head touch the floor. The floor has priority in contacts,
so its friction coefficient (a run parameter, by default the robot file's `paw_friction`) is
the paw–floor friction.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import mujoco
import numpy as np

from quadgait.robots import Chain, Leg, Robot
from quadgait.sim import servo
from quadgait.sim.floor import Floor, add_floor

DEFAULT_TIMESTEP = 0.002
"""Physics time step, s (4 steps per 8 ms motion frame)."""
SERVO_COUNT = 12
"""Controls 0–11 are the servos' position targets (the robot file's joint order)."""

_LEG_AXES = {
    # Joint axes and link offsets in the leg frame (kinematics module docstring).
    Chain.ROTATOR_ABDUCTOR_KNEE: ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    Chain.ABDUCTOR_HIP_KNEE: ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)),
}


@dataclass(frozen=True)
class Variation:
    """How one simulated robot differs from the nominal one (for calibration, robust tuning).

    ``strength`` scales each servo's torque limit (12 values, or one for all); ``com_offset``
    moves the torso's centre of mass (m, body frame); ``extra_mass`` adds to the torso (kg);
    ``floor_friction`` replaces the robot file's paw friction; ``timestep`` is the physics step
    (s); ``no_load_speed_scale`` scales every servo's no-load speed; ``floor_softness`` is the
    contact's time constant (s, MuJoCo's solref; its default 0.02 where None): larger is softer,
    and paws sink deeper. ``gains`` scales the servos' (kp, kd); ``latency`` replaces the robot
    file's servo latency (frames) where given; ``floor`` is what the robot walks on (None: the
    flat plane; `quadgait.sim.floor`).
    """

    strength: float | tuple[float, ...] = 1.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    extra_mass: float = 0.0
    floor_friction: float | None = None
    timestep: float = DEFAULT_TIMESTEP
    no_load_speed_scale: float = 1.0
    floor_softness: float | None = None
    gains: tuple[float, float] = (1.0, 1.0)
    latency: int | None = None
    floor: Floor | None = None
    extra: dict = field(default_factory=dict, compare=False)

    @classmethod
    def sample(
        cls,
        rng: np.random.Generator,
        robot_mass: float,
        strength_spread: float = 0.15,
        com_shift: float = 0.010,
        extra_mass_share: float = 0.10,
        **settings: float,
    ) -> Variation:
        """A random robot unlike the nominal one, as its real siblings are (paper §8: "it may
        turn a bit after a few steps"): each servo's strength within ±`strength_spread`, the
        torso's centre of mass moved by up to `com_shift` m (a uniform direction, a uniform
        distance), up to `extra_mass_share` of the robot's mass added to the torso. `settings`
        (timestep, floor_friction, no_load_speed_scale) pass through."""
        strength = 1.0 + rng.uniform(-strength_spread, strength_spread, 12)
        direction = rng.normal(size=3)
        direction /= max(float(np.linalg.norm(direction)), 1e-12)
        offset = direction * rng.uniform(0.0, com_shift)
        return cls(
            strength=tuple(float(x) for x in strength.round(4)),
            com_offset=tuple(float(x) for x in offset.round(5)),
            extra_mass=round(float(rng.uniform(0.0, extra_mass_share * robot_mass)), 4),
            **settings,
        )

    def latency_frames(self, robot: Robot) -> int:
        return robot.servo.latency_frames if self.latency is None else self.latency

    def lead(self, robot: Robot) -> float:
        """kd/kp of this robot's servos, s: how far ahead the target's speed moves a control."""
        return robot.servo.kd * self.gains[1] / (robot.servo.kp * self.gains[0])

    def strengths(self) -> np.ndarray:
        values = np.broadcast_to(np.asarray(self.strength, dtype=float), (12,))
        if not np.all(values > 0):
            raise ValueError(f"strength must be positive, got {self.strength!r}")
        return values


def mirror(leg: Leg) -> np.ndarray:
    """D, the diagonal (3,) taking leg-frame vectors to body-frame vectors."""
    return np.array([-1.0 if leg.mirror_x else 1.0, float(leg.side), 1.0])


def build(
    robot: Robot, variation: Variation | None = None, floor_geoms: int | None = None
) -> mujoco.MjSpec:
    """The MuJoCo model of a robot as an `MjSpec` (compile it with `.compile()`).
    `floor_geoms`: the geoms its floor must hold (`quadgait.sim.floor.add_floor`), where
    models on different floors must step in one batch."""
    variation = variation or Variation()
    _check(robot, variation)
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.compiler.degree = False  # every angle in quadgait is in radians
    spec.option.timestep = variation.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1])
    _add_floor(spec, variation.floor_friction or robot.paw_friction, variation, floor_geoms)
    torso = _add_torso(spec.worldbody, robot, variation)
    strengths = variation.strengths().reshape(4, 3)
    for index, leg in enumerate(robot.legs.values()):
        _add_leg(spec, torso, robot, leg, strengths[index], variation.gains)
    _add_back_emf(spec, robot, variation)
    return spec


def _check(robot: Robot, variation: Variation) -> None:
    if not (len(variation.gains) == 2 and all(g > 0 for g in variation.gains)):
        raise ValueError(f"gains must be two positive scales (kp, kd), got {variation.gains!r}")
    if variation.latency is not None and not 0 <= variation.latency <= 16:
        raise ValueError(f"latency must lie in 0…16 frames, got {variation.latency!r}")
    if not variation.timestep > 0:
        raise ValueError(f"timestep must be positive, got {variation.timestep!r}")
    if not robot.body.mass + variation.extra_mass > 0:
        raise ValueError(
            f"extra_mass {variation.extra_mass!r} kg leaves the torso without mass "
            f"(it has {robot.body.mass} kg)"
        )
    friction = variation.floor_friction or robot.paw_friction
    if not friction > 0:
        raise ValueError(f"floor_friction must be positive, got {friction!r}")
    if (
        variation.floor_softness is not None
        and not variation.floor_softness > 2 * variation.timestep
    ):
        raise ValueError(
            f"floor_softness must exceed two time steps ({2 * variation.timestep:g} s), "
            f"got {variation.floor_softness!r}"
        )


def _add_floor(
    spec: mujoco.MjSpec, friction: float, variation: Variation, geoms: int | None
) -> None:
    add_floor(spec, variation.floor or Floor(), friction, variation.floor_softness, geoms)


def _add_torso(world: mujoco.MjsBody, robot: Robot, variation: Variation) -> mujoco.MjsBody:
    body = robot.body
    torso = world.add_body(name="torso", pos=[0, 0, 0.3])
    torso.add_freejoint(name="root")
    torso.add_site(name="imu", pos=[0, 0, 0])
    half = [size / 2 for size in body.size]
    torso.add_geom(
        name="torso",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        mass=body.mass + variation.extra_mass,
        pos=list(variation.com_offset),
        rgba=[0.9, 0.9, 0.92, 1],
    )
    if body.head_mass > 0:
        torso.add_geom(
            name="head",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[min(half[1], half[2]), 0, 0],
            pos=list(body.head_position),
            mass=body.head_mass,
            rgba=[0.9, 0.9, 0.92, 1],
        )
    return torso


def _add_leg(
    spec: mujoco.MjSpec,
    torso: mujoco.MjsBody,
    robot: Robot,
    leg: Leg,
    strengths: np.ndarray,
    gains: tuple[float, float],
) -> None:
    flip = mirror(leg)
    handedness = float(np.prod(flip))  # det(D)
    axes = [handedness * flip * np.array(axis) for axis in _LEG_AXES[leg.chain]]
    offsets = [flip * np.array(v) for v in ((0, leg.l1, 0), (0, 0, -leg.l2), (0, 0, -leg.l3))]
    thin = 0.25 * robot.paw_radius + 0.002
    limb = {"contype": 0, "conaffinity": 0, "rgba": [0.3, 0.3, 0.35, 1]}

    first = torso.add_body(name=f"{leg.name}_1", pos=list(leg.shoulder))
    second = first.add_body(name=f"{leg.name}_2", pos=list(offsets[0]))
    third = second.add_body(name=f"{leg.name}_3", pos=list(offsets[1]))
    # Masses: a tenth of the upper limb's in the first joint's hub (a moving body needs mass),
    # the rest between the second joint and the knee; the lower limb's along it and in the paw.
    first.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[thin * 2, 0, 0], mass=0.1 * leg.upper_mass, **limb
    )
    second.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, 0, *offsets[1]],
        size=[thin, 0, 0],
        mass=0.9 * leg.upper_mass,
        **limb,
    )
    third.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, 0, *offsets[2]],
        size=[thin, 0, 0],
        mass=0.5 * leg.lower_mass,
        **limb,
    )
    _add_paw(spec, third, robot, leg, offsets[2])
    _add_servos(spec, robot, leg, axes, (first, second, third), strengths, gains)


def _add_paw(
    spec: mujoco.MjSpec, lower: mujoco.MjsBody, robot: Robot, leg: Leg, at: np.ndarray
) -> None:
    paw = lower.add_geom(
        name=f"{leg.name}_paw",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[robot.paw_radius, 0, 0],
        pos=list(at),
        mass=0.5 * leg.lower_mass,
        rgba=[0.2, 0.2, 0.2, 1],
    )
    paw.condim = 3
    # The paw site is a sphere a little larger than the paw: a touch sensor on it reports the
    # normal force of the paw's contacts, so "on the floor" is measured, not guessed.
    lower.add_site(
        name=f"{leg.name}_paw",
        pos=list(at),
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[robot.paw_radius * 1.05, 0, 0],
        rgba=[0, 0, 0, 0],
    )
    spec.add_sensor(
        name=f"{leg.name}_touch",
        type=mujoco.mjtSensor.mjSENS_TOUCH,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=f"{leg.name}_paw",
    )


def _add_servos(spec, robot: Robot, leg: Leg, axes, bodies, strengths, gains) -> None:
    """A hinge per joint in its range, driven by its servo (`servo.add_servo`)."""
    for joint, axis, parent, strength in zip(leg.joints, axes, bodies, strengths, strict=True):
        hinge = parent.add_joint(
            name=joint.name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=list(axis),
            range=[joint.lower, joint.upper],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            armature=robot.servo.armature,
        )
        servo.add_servo(spec, hinge, joint, robot.servo, joint.max_torque * strength, gains)


def _add_back_emf(spec: mujoco.MjSpec, robot: Robot, variation: Variation) -> None:
    """One back-EMF damper per joint, added after all twelve servos, so that controls 0–11
    stay the servos'."""
    joints = [joint for leg in robot.legs.values() for joint in leg.joints]
    for joint, strength in zip(joints, variation.strengths(), strict=True):
        no_load = joint.no_load_speed * variation.no_load_speed_scale
        servo.add_back_emf(spec, joint, joint.max_torque * strength, no_load)


def joint_torque(data: mujoco.MjData) -> np.ndarray:
    """The torque each servo applies at its joint (12,), N·m: its actuator and back-EMF summed,
    clipped to the stall torque (the joints' actuator force)."""
    return data.qfrc_actuator[6:]


def compile_model(
    robot: Robot, variation: Variation | None = None, floor_geoms: int | None = None
) -> mujoco.MjModel:
    """Build and compile the model (`build`)."""
    return build(robot, variation, floor_geoms).compile()


def to_mjcf(robot: Robot, variation: Variation | None = None) -> str:
    """The model as MJCF (XML) text, for replaying runs in plain MuJoCo.

    The physics time step is always written out: MuJoCo's `to_xml` leaves out a value equal to
    its default (0.002 s), and a reader should not have to know that default to replay a run.
    """
    spec = build(robot, variation)
    spec.compile()
    xml = spec.to_xml()
    # `build` sets a non-default integrator, so the <option> tag is always there.
    option = re.search(r"<option\b[^>]*>", xml)
    if "timestep=" not in option.group():
        start = option.start() + len("<option")
        xml = f'{xml[:start]} timestep="{spec.option.timestep:.12g}"{xml[start:]}'
    return xml
