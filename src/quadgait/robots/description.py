"""What is a robot, to quadgait? The schema of a robot description (one YAML file per robot).

A robot is its body (size, masses), its servos' figures, the ranges its gaits may take, and four
legs named fl, fr, rl, rr, each with its shoulder position, limb lengths l1, l2, l3, knee branch,
and three joints with their ranges, speed limits and servo torque figures. The models here
validate a file as it is loaded (`quadgait.robots.loader`) and give the arrays the rest of
quadgait works on (`Robot.joint_array`).
"""

from __future__ import annotations

import enum
from functools import cached_property
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

LEG_NAMES: tuple[str, ...] = ("fl", "fr", "rl", "rr")
"""Leg order everywhere in quadgait: front-left, front-right, rear-left, rear-right."""

Positive = Annotated[float, Field(gt=0)]
Vector3 = tuple[float, float, float]


class Chain(enum.StrEnum):
    """The order of a leg's three joints, from the body out."""

    ROTATOR_ABDUCTOR_KNEE = "rotator-abductor-knee"
    """The paper's chain (AIBO): rotator about the lateral axis, then abductor, then knee."""
    ABDUCTOR_HIP_KNEE = "abductor-hip-knee"
    """Abduction (roll) first, then hip pitch, then knee: Pupper, SpotMicro, Unitree Go1/Go2."""


class _Strict(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Joint(_Strict):
    """One servo: its range, recommended speed limit and torque–speed figures (SI units)."""

    name: str
    lower: float = Field(description="lowest allowed angle, rad")
    upper: float = Field(description="highest allowed angle, rad")
    max_speed: Positive = Field(description="speed limit, rad/s")
    max_torque: Positive = Field(description="stall torque limit, N·m")
    no_load_speed: Positive = Field(description="speed at which the torque falls to zero, rad/s")

    @model_validator(mode="after")
    def _range_is_ordered(self) -> Joint:
        if not self.lower < self.upper:
            raise ValueError(f"lower ({self.lower}) must be below upper ({self.upper})")
        return self


class Leg(_Strict):
    """One 3-joint leg. Lengths in metres; `shoulder` is the first joint's axis in the body frame.

    The leg frame has x forward, y outward from the body's centre line, z up, origin on the first
    joint's axis. `mirror_x` flips x for legs built as a front-to-back mirror image (the AIBO's
    rear legs), so that one set of joint signs serves all four legs.
    """

    name: str
    chain: Chain
    shoulder: Vector3
    l1: float = Field(ge=0, description="shoulder offset, m")
    l2: Positive = Field(description="upper limb, m")
    l3: Positive = Field(description="lower limb to the paw centre, m")
    knee: Literal[1, -1] = Field(description="knee branch used when walking")
    mirror_x: bool = False
    joints: tuple[Joint, Joint, Joint]
    upper_mass: Positive = Field(description="kg")
    lower_mass: Positive = Field(description="kg")

    @property
    def side(self) -> int:
        """+1 for a left leg, -1 for a right leg (the sign of the shoulder's y)."""
        return 1 if self.shoulder[1] > 0 else -1

    @property
    def lower(self) -> np.ndarray:
        return np.array([joint.lower for joint in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([joint.upper for joint in self.joints])

    @property
    def max_speed(self) -> np.ndarray:
        return np.array([joint.max_speed for joint in self.joints])


class Servo(_Strict):
    """How the joints' servos are built, shared by the robot's joints (the simulator's figures;
    `quadgait.sim.servo` says how they act).

    A DC motor (each joint's `max_torque` at stall, `no_load_speed`) behind a digital PD on the
    error whose gains are shares of full drive: `kp` per radian, `kd` per rad/s, so that a
    stronger motor changes torque, not lag. `latency_frames`: motion frames between the
    engine's computing a frame and the servo's acting on it (the command pipeline's buffers).
    """

    kp: Positive = Field(description="proportional gain, share of full drive per rad")
    kd: float = Field(ge=0, description="derivative gain on the error, share per rad/s")
    latency_frames: int = Field(ge=0, le=16, description="frames from the engine to the servo")
    armature: float = Field(ge=0, description="reflected rotor inertia, kg·m²")


class Body(_Strict):
    """The torso as a box, and the head as a point mass where it sits."""

    size: Vector3 = Field(description="torso box length, width, height, m")
    mass: Positive = Field(description="torso mass without head and legs, kg")
    head_mass: float = Field(ge=0, description="kg")
    head_position: Vector3 = Field(description="head's centre of mass in the body frame, m")


class GaitLimits(_Strict):
    """The ranges a gait's posture parameters may take on this robot (paper §5 for the AIBO).

    Each is a [lowest, highest] pair: shoulder heights above the floor (FH, BH), paw lift
    heights (FrontZ, BackZ), stroke period.
    """

    height: tuple[Positive, Positive] = Field(description="FH, BH: shoulder height range, m")
    lift: tuple[float, float] = Field(description="FrontZ, BackZ: lift height range, m")
    period: tuple[Positive, Positive] = Field(description="stroke period range, s")

    @model_validator(mode="after")
    def _ranges_are_ordered(self) -> GaitLimits:
        for field in ("height", "lift", "period"):
            low, high = getattr(self, field)
            if not 0 <= low < high:
                raise ValueError(f"{field} must be [lowest, highest] with 0 <= lowest < highest")
        return self


class Robot(_Strict):
    """A whole robot description, as loaded from its data file."""

    name: str
    title: str
    chain: Chain
    motion_frame: Positive = Field(description="period of one motion frame, s")
    paw_radius: float = Field(ge=0, description="m")
    paw_friction: Positive = Field(description="sliding friction coefficient of the paw")
    body: Body
    servo: Servo
    gait_limits: GaitLimits
    legs: dict[str, Leg]
    default_gait: str = Field(
        "trot", description="the gait the robot starts with: its best honest shipped gait"
    )

    @model_validator(mode="before")
    @classmethod
    def _legs_share_the_chain(cls, data: object) -> object:
        # The chain is stated once for the robot; each leg carries it so kinematics needs only
        # the leg. The leg's name is its key. Top-level keys starting with "x-" hold YAML
        # anchors shared by the legs and are not fields.
        if isinstance(data, dict):
            data = {key: value for key, value in data.items() if not str(key).startswith("x-")}
        if isinstance(data, dict) and isinstance(data.get("legs"), dict):
            legs = {}
            for key, leg in data["legs"].items():
                if isinstance(leg, dict):
                    leg = {"name": key, "chain": data.get("chain"), **leg}
                legs[key] = leg
            data = {**data, "legs": legs}
        return data

    @model_validator(mode="after")
    def _four_legs_in_place(self) -> Robot:
        if tuple(sorted(self.legs)) != tuple(sorted(LEG_NAMES)):
            raise ValueError(
                f"legs must be exactly {', '.join(LEG_NAMES)}; got {sorted(self.legs)}"
            )
        for name, leg in self.legs.items():
            x, y, _ = leg.shoulder
            if (x > 0) != name.startswith("f") or (y > 0) != (name[1] == "l"):
                raise ValueError(
                    f"legs.{name}.shoulder {leg.shoulder}: a front leg needs x > 0, a rear leg "
                    "x < 0, a left leg y > 0 and a right leg y < 0 (x forward, y left)"
                )
        # Keep the legs in the canonical order whatever order the file used.
        object.__setattr__(self, "legs", {name: self.legs[name] for name in LEG_NAMES})
        return self

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """The twelve joint names in the order of every joint array: legs fl, fr, rl, rr."""
        return tuple(joint.name for leg in self.legs.values() for joint in leg.joints)

    @property
    def total_mass(self) -> float:
        legs = sum(leg.upper_mass + leg.lower_mass for leg in self.legs.values())
        return self.body.mass + self.body.head_mass + legs

    def joint_array(self, field: str) -> np.ndarray:
        """A (4, 3) array of one joint field (`lower`, `upper`, `max_speed`, ...) in leg order."""
        return np.array(
            [[getattr(joint, field) for joint in leg.joints] for leg in self.legs.values()]
        )
