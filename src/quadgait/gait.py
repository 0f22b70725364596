"""What is a gait, and when is each leg on the floor? (paper §5, Fig. 3)

A gait holds every parameter of the paper's §5, in SI units:

=====================  ======  ==========================================================
field                  paper   meaning
=====================  ======  ==========================================================
``front_foot``         foot    front paws' stroke centre (x forward, y outward) relative to
``back_foot``          pos.    the shoulder, on the floor, in the level body frame, m
``front_height``       FH      height of the front shoulders above the floor, m
``back_height``        BH      height of the rear shoulders above the floor, m
``power_ratio``        β       fraction of the period each paw is on the floor, 0–1
``diagonal_phase``     φ       phase difference from the front-left to the rear-right leg
``left_right_phase``   α       phase difference from the left to the right legs, 0–1
``period``             Phase   duration of one stroke, s
``stroke``             Stroke  swing shape: rectangle, hermite, half_ellipse, bezier
``front_lift``         FrontZ  lift height of the front paws, m
``back_lift``          BackZ   lift height of the rear paws, m
``swing_rise``         —       trapezoid swing: fraction of the swing spent rising
``swing_fall``         —       trapezoid swing: fraction of the swing spent coming down
``swing_lead``         —       trapezoid swing: how early it starts rising, before lift-off,
                               as a fraction of the swing's duration
``front_lead``         —       how far ahead of the gait clock the engine commands the front
``back_lead``          —       and rear paws, s: makes up for the servos' lag behind their
                               targets (stance and swing still follow the clock)
``step_fraction``      —       the share of its step limit the gait uses at most (1: all)
``side_scale``         —       sideways, the share is ``step_fraction`` times this (at most
                               1), blended between as an ellipse: a body may track a longer
                               step sideways than forward, or a shorter one (default 1)
``turn_scale``         —       turning, the share is this many times the translation's: a
                               turn's strokes count this many times shorter against the
                               shares, never past the legs' whole reach (default 1)
``step_limit``         —       what bounds a step: ``joint_speed`` (the designed path must
                               need no joint faster than its recommended speed) or ``reach``
                               (reach and joint ranges alone, the paper's maximum step; the
                               engine's rate limit then shapes the path at speed)
=====================  ======  ==========================================================

The paper's symbols (``FH``, ``beta``, ``phi``, ``alpha``, ``FrontZ``, ...) are accepted as
aliases on input. `Gait` checks what holds for any robot; `check` adds the ranges of a
particular robot (for the ERS-210 the paper's: FH, BH 50–150 mm, FrontZ, BackZ 0–35 mm). Every
reader of gaits — files, CLI, protocol, studio — goes through `parse`.

Leg timing: each leg's phase is the gait clock plus an offset. Phase 0 is touchdown; the paw is
on the floor for phases [0, β). The offsets follow the paper's definitions of α and φ:
fl 0, fr α, rr φ, rl φ − α (modulo 1). Walk, trot, pace, bound and gallop are presets.
"""

from __future__ import annotations

import enum
import os
from pathlib import Path
from typing import Any

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, field_validator

from quadgait.files import DataFileError, describe_validation_error, dump_yaml, read_yaml
from quadgait.files import write_atomically as _write_atomically
from quadgait.robots import Robot
from quadgait.stroke import Shape

PRESETS_DIR = Path(__file__).parent / "gaits"
PRESET_NAMES: tuple[str, ...] = ("walk", "trot", "pace", "bound", "gallop")

FootPosition = tuple[float, float]

# Ranges every robot shares: field -> (paper symbol, lowest, highest, unit). A robot narrows the
# posture ranges further (`check`); the paper's ranges for the ERS-210 live in its robot file.
BOUNDS: dict[str, tuple[str, float, float, str]] = {
    "front_height": ("FH", 0.001, 1.0, "m"),
    "back_height": ("BH", 0.001, 1.0, "m"),
    "power_ratio": ("beta", 0.0, 1.0, ""),
    "diagonal_phase": ("phi", 0.0, 1.0, ""),
    "left_right_phase": ("alpha", 0.0, 1.0, ""),
    "period": ("period", 0.001, 60.0, "s"),
    "front_lift": ("FrontZ", 0.0, 0.5, "m"),
    "back_lift": ("BackZ", 0.0, 0.5, "m"),
    "step_fraction": ("step_fraction", 0.05, 1.0, ""),
    "side_scale": ("side_scale", 0.2, 5.0, ""),
    "turn_scale": ("turn_scale", 0.2, 5.0, ""),
    "swing_rise": ("swing_rise", 0.02, 1.0, ""),
    "swing_fall": ("swing_fall", 0.02, 1.0, ""),
    "swing_lead": ("swing_lead", 0.0, 1.0, ""),
    "front_lead": ("front_lead", 0.0, 0.2, "s"),
    "back_lead": ("back_lead", 0.0, 0.2, "s"),
}
FOOT_BOUND = 0.5
"""Largest |x| or |y| of a foot position relative to its shoulder, m, for any robot."""


class StepLimit(enum.StrEnum):
    """What bounds a gait's step (see `quadgait.feasibility.step_limits`)."""

    JOINT_SPEED = "joint_speed"
    """Every sampled point of the designed stroke is reachable, in range, and needs no joint
    faster than its recommended speed: the engine's targets follow the designed path."""
    REACH = "reach"
    """Reachable and in range only (the paper's maximum step). At speed the engine's rate limit
    shapes the path; `quadgait.plots.commanded_stroke` shows the path it really commands."""


_CHOICES: dict[str, tuple[type[enum.StrEnum], str]] = {
    "stroke": (Shape, "stroke shape"),
    "step_limit": (StepLimit, "step limit"),
}


class GaitError(ValueError):
    """A gait parameter is missing, of the wrong type, or outside its allowed range.

    `field` names the first offending parameter where there is one.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class Gait(BaseModel):
    """One gait: every parameter of the paper's §5 (SI units). Immutable; see `replace`."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = "custom"
    description: str = ""
    front_foot: FootPosition = Field(description="front stroke centre (x, y outward), m")
    back_foot: FootPosition = Field(description="rear stroke centre (x, y outward), m")
    front_height: float = Field(description="FH: front shoulder height above floor, m")
    back_height: float = Field(description="BH: rear shoulder height above floor, m")
    power_ratio: float = Field(description="beta: fraction of the period on the floor")
    diagonal_phase: float = Field(description="phi: phase from fl to rr")
    left_right_phase: float = Field(description="alpha: phase from left to right")
    period: float = Field(description="duration of one stroke, s")
    stroke: Shape = Field(description="swing shape")
    front_lift: float = Field(description="FrontZ: front paw lift height, m")
    back_lift: float = Field(description="BackZ: rear paw lift height, m")
    swing_rise: float = Field(0.25, description="trapezoid: share of the swing spent rising")
    swing_fall: float = Field(0.25, description="trapezoid: share of the swing coming down")
    swing_lead: float = Field(0.0, description="trapezoid: rise starts this early (of swing)")
    front_lead: float = Field(0.0, description="front targets lead the gait clock by this, s")
    back_lead: float = Field(0.0, description="rear targets lead the gait clock by this, s")
    step_limit: StepLimit = Field(StepLimit.JOINT_SPEED, description="what bounds a step")
    step_fraction: float = Field(1.0, description="share of the step limit the gait uses")
    side_scale: float = Field(1.0, description="sideways share: step_fraction × this (≤ 1)")
    turn_scale: float = Field(1.0, description="turning share: the translation's × this")

    @field_validator(*BOUNDS)
    @classmethod
    def _in_range(cls, value: float, info: pydantic.ValidationInfo) -> float:
        _, low, high, unit = BOUNDS[info.field_name]
        if not low <= value <= high:  # also rejects NaN
            unit = f" {unit}" if unit else ""
            raise ValueError(f"{value:g}{unit} is outside {low:g} to {high:g}{unit}")
        return value

    @field_validator("front_foot", "back_foot")
    @classmethod
    def _foot_in_range(cls, value: FootPosition) -> FootPosition:
        if not all(abs(coordinate) <= FOOT_BOUND for coordinate in value):
            raise ValueError(f"each coordinate must be within ±{FOOT_BOUND:g} m")
        return value

    @field_validator("stroke", "step_limit", mode="before")
    @classmethod
    def _known_choice(cls, value: object, info: pydantic.ValidationInfo) -> object:
        choices, label = _CHOICES[info.field_name]
        if isinstance(value, str) and value not in {choice.value for choice in choices}:
            allowed = ", ".join(choice.value for choice in choices)
            raise ValueError(f"unknown {label} {value!r}; allowed: {allowed}")
        return value

    def replace(self, robot: Robot | None = None, /, **changes: Any) -> Gait:
        """A validated copy with some parameters changed (names or the paper's symbols); with a
        robot, also checked against that robot's ranges (`parse`)."""
        return parse({**self.model_dump(), **normalise(changes)}, robot)

    @property
    def leg_phase_offsets(self) -> np.ndarray:
        """(4,) phase offsets of legs fl, fr, rl, rr from α and φ (modulo 1)."""
        return phase_offsets(self.left_right_phase, self.diagonal_phase)

    def to_yaml(self) -> str:
        data = self.model_dump(mode="json")
        return dump_yaml(data, header=f"quadgait gait: {self.name}")


SYMBOLS: dict[str, str] = {symbol: name for name, (symbol, *_) in BOUNDS.items() if symbol != name}
"""The paper's symbols (FH, BH, beta, phi, alpha, FrontZ, BackZ) -> field names."""


RETIRED_FIELDS = ("expected_feasible",)
"""Fields older gait files may hold that mean nothing now, dropped on reading: whether a robot
can walk a gait is computed (`feasibility.walkable`), never declared."""


def normalise(data: dict[str, Any]) -> dict[str, Any]:
    """Rename the paper's symbols to field names (a later key wins over an earlier one), and
    drop the `RETIRED_FIELDS`."""
    return {
        SYMBOLS.get(key, key): value for key, value in data.items() if key not in RETIRED_FIELDS
    }


def phase_offsets(left_right_phase: Any, diagonal_phase: Any) -> np.ndarray:
    """Phase offsets (..., 4) of legs fl, fr, rl, rr: 0, α, φ − α, φ (modulo 1).

    α is the phase difference from each left leg to the right leg beside it, φ from the
    front-left to the rear-right leg (paper §5).
    """
    alpha = np.asarray(left_right_phase, dtype=float)
    phi = np.asarray(diagonal_phase, dtype=float)
    return np.stack((np.zeros_like(alpha), alpha, phi - alpha, phi), axis=-1) % 1.0


def parse(data: dict[str, Any] | Gait, robot: Robot | None = None) -> Gait:
    """The one validation layer for gaits: a mapping (file, CLI, protocol, studio) -> `Gait`.

    With a robot, also checks that robot's ranges. Raises `GaitError` naming each offending
    field, the value given and the range allowed.
    """
    if isinstance(data, Gait):
        gait = data
    else:
        if not isinstance(data, dict):
            raise GaitError(f"a gait is a mapping of parameters, got {type(data).__name__}")
        if robot is not None:  # the robot's own range named first, not the one all share
            _check_narrowed(normalise(data), robot)
        try:
            gait = Gait.model_validate(normalise(data))
        except pydantic.ValidationError as error:
            first = error.errors()[0]["loc"]
            raise GaitError(
                "invalid gait:\n" + describe_validation_error(error, "  "),
                str(first[0]) if first else None,
            ) from None
    if robot is not None:
        check(gait, robot)
    return gait


ROBOT_LIMITS: dict[str, str] = {
    "front_height": "height",
    "back_height": "height",
    "front_lift": "lift",
    "back_lift": "lift",
    "period": "period",
}
"""Gait fields a robot narrows with its own `gait_limits`, and which of its limits: the one
table `check` applies and the studio's ranges follow."""


def _outside(field: str, value: float, robot: Robot) -> str | None:
    """What is wrong with `value` for a field the robot narrows (`ROBOT_LIMITS`), or None."""
    low, high = getattr(robot.gait_limits, ROBOT_LIMITS[field])
    if low <= value <= high:  # NaN is outside
        return None
    symbol, unit = BOUNDS[field][0], BOUNDS[field][3]
    return (
        f"{field} ({symbol}) = {value:g} {unit} is outside the {robot.name} range "
        f"{low:g} to {high:g} {unit}"
    )


def check(gait: Gait, robot: Robot) -> None:
    """Raise `GaitError` if the gait's posture lies outside the robot's gait limits."""
    problems = {field: _outside(field, getattr(gait, field), robot) for field in ROBOT_LIMITS}
    problems = {field: problem for field, problem in problems.items() if problem}
    if problems:
        raise GaitError(
            f"gait {gait.name!r} does not suit {robot.name}:\n"
            + "\n".join(f"  {problem}" for problem in problems.values()),
            next(iter(problems)),
        )


def _check_narrowed(data: dict[str, Any], robot: Robot) -> None:
    """Raise `GaitError` if a given value (`data` normalised) of a field the robot narrows lies
    outside the robot's range: `parse` checks it before the ranges every robot shares
    (`BOUNDS`), so that a typed FH of 1020 mm is told the robot's 50 to 150 mm, not 1 to 1000."""
    for field, value in data.items():
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if field in ROBOT_LIMITS and number and (problem := _outside(field, value, robot)):
            raise GaitError(problem, field)


def load(path: str | os.PathLike[str], robot: Robot | None = None) -> Gait:
    """Read a gait file (YAML); with a robot, also check that robot's ranges."""
    try:
        data = read_yaml(path)
    except DataFileError as error:
        raise GaitError(str(error)) from None
    try:
        return parse(data, robot)
    except GaitError as error:
        raise GaitError(f"{path}: {error}", error.field) from None


def save(gait: Gait, path: str | os.PathLike[str]) -> None:
    """Write a gait file atomically: readers see the old file or the whole new one."""
    _write_atomically(path, gait.to_yaml())


def gait_files(folder: str | os.PathLike[str] = PRESETS_DIR) -> list[Path]:
    """The gait files in a folder, by name: its YAML files but the odometry calibrations that
    sit beside them (`NAME.calibration.yaml`, `quadgait.calibration`)."""
    found = Path(folder).glob("*.yaml")
    return sorted(path for path in found if not path.name.endswith(".calibration.yaml"))


def preset(name: str) -> Gait:
    """A shipped gait by name: walk, trot, pace, bound, gallop, or any file in `gaits/`."""
    path = PRESETS_DIR / f"{name}.yaml"
    if not path.exists():
        shipped = ", ".join(p.stem for p in gait_files())
        raise GaitError(f"unknown gait {name!r}; shipped gaits are {shipped} (or give a path)")
    return load(path)


def resolve(name_or_path: str | os.PathLike[str], robot: Robot | None = None) -> Gait:
    """A preset name or a gait file path -> `Gait` (checked against the robot if given)."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or os.sep in text:
        return load(name_or_path, robot)
    gait = preset(text)
    if robot is not None:
        check(gait, robot)
    return gait


def in_air(phase: np.ndarray, power_ratio: Any) -> np.ndarray:
    """True where a leg at this phase is swinging (the paper's Fig. 3 is nonzero there)."""
    return np.asarray(phase) % 1.0 >= power_ratio


def timing_diagram(gait: Gait, samples: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """The paper's Fig. 3 as data: clock phases (samples,) and swing flags (4, samples).

    Row i is leg fl, fr, rl, rr; True while that paw is in the air.
    """
    clock = np.arange(samples) / samples
    phases = (clock[None, :] + gait.leg_phase_offsets[:, None]) % 1.0
    return clock, in_air(phases, gait.power_ratio)
