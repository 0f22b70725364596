"""Which gaits does a search try? The search space: parameters, their bounds, what stays fixed.

A search space is a YAML file (the shipped ones live in `spaces/`, one per robot):

    robot: ers210
    fixed:                      # gait fields every candidate shares
      stroke: trapezoid
      step_limit: reach
    parameters:                 # gait field -> [low, high], or {low, high, log: true}
      power_ratio: [0.35, 0.70]
      period: {low: 0.18, high: 0.60, log: true}
      front_foot.x: [-0.03, 0.05]      # one coordinate of a foot position (x or y)
    constraints:
      swing_contact: 0.08       # largest share of swing time a paw may touch the floor
      tilt: 15                  # largest roll or pitch, degrees

Every other field comes from the start gait. Bounds are checked against the gait's own
ranges and the robot's (for the ERS-210 the paper's FH, BH 50–150 mm, FrontZ, BackZ 0–35 mm):
a space cannot make the search leave them. A candidate is a point in the unit cube, one
coordinate per parameter, so that CMA-ES, random search and the policy gradient all search the
same space with the same step sizes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadgait import gait as gait_module
from quadgait.files import DataFileError, read_yaml
from quadgait.gait import BOUNDS, FOOT_BOUND, Gait
from quadgait.robots import Robot

SPACES_DIR = Path(__file__).parent / "spaces"

_FOOT_FIELDS = {"front_foot", "back_foot"}
_AXES = {"x": 0, "y": 1}
_ROBOT_RANGES = {
    "front_height": "height",
    "back_height": "height",
    "front_lift": "lift",
    "back_lift": "lift",
    "period": "period",
}


class SpaceError(ValueError):
    """A search space file is broken: `field` names the offending entry."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Parameter:
    """One searched quantity: a gait field (or one coordinate of a foot) within [low, high]."""

    name: str
    low: float
    high: float
    log: bool = False

    def value(self, unit: float) -> float:
        """The parameter's value at `unit` in [0, 1]."""
        unit = min(max(unit, 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.low) + unit * (math.log(self.high) - math.log(self.low)))
        return self.low + unit * (self.high - self.low)

    def unit(self, value: float) -> float:
        """Where `value` lies in [0, 1] (clipped)."""
        if self.log:
            position = (math.log(value) - math.log(self.low)) / (
                math.log(self.high) - math.log(self.low)
            )
        else:
            position = (value - self.low) / (self.high - self.low)
        return min(max(position, 0.0), 1.0)


@dataclass(frozen=True)
class SearchSpace:
    """The parameters a search varies, the fields it fixes, and the constraints it keeps."""

    robot: str
    parameters: tuple[Parameter, ...]
    fixed: Mapping[str, Any] = field(default_factory=dict)
    swing_contact: float = 0.08
    tilt: float = math.radians(15.0)
    source: str = ""

    @property
    def names(self) -> list[str]:
        return [parameter.name for parameter in self.parameters]

    def gait(self, base: Gait, unit: Sequence[float], name: str) -> Gait:
        """The gait at point `unit` (one value in [0, 1] per parameter); raises GaitError."""
        changes: dict[str, Any] = dict(self.fixed)
        feet = {key: list(getattr(base, key)) for key in _FOOT_FIELDS}
        for parameter, position in zip(self.parameters, unit, strict=True):
            value = round(parameter.value(float(position)), 5)
            field_name, _, axis = parameter.name.partition(".")
            if axis:
                feet[field_name][_AXES[axis]] = value
            else:
                changes[field_name] = value
        changes.update({key: tuple(value) for key, value in feet.items()})
        return base.replace(name=name, **changes)

    def point(self, gait: Gait) -> np.ndarray:
        """Where a gait lies in the unit cube (clipped to the bounds)."""
        values = []
        for parameter in self.parameters:
            field_name, _, axis = parameter.name.partition(".")
            value = getattr(gait, field_name)
            values.append(parameter.unit(float(value[_AXES[axis]] if axis else value)))
        return np.array(values)


def load(path: str | os.PathLike[str], robot: Robot) -> SearchSpace:
    """Read and check a search space file for a robot; raises SpaceError naming the entry."""
    try:
        data = read_yaml(path)
    except DataFileError as error:
        raise SpaceError(str(error)) from None
    try:
        return parse(data, robot, source=str(path))
    except SpaceError as error:
        raise SpaceError(f"{path}: {error}", error.field) from None


def shipped(robot: Robot) -> SearchSpace:
    """The search space shipped for this robot (`spaces/<robot>.yaml`)."""
    path = SPACES_DIR / f"{robot.name}.yaml"
    if not path.exists():
        names = ", ".join(sorted(p.stem for p in SPACES_DIR.glob("*.yaml")))
        raise SpaceError(
            f"no search space is shipped for {robot.name!r} (there are: {names}); "
            "write one and pass it with --space"
        )
    return load(path, robot)


def parse(data: Any, robot: Robot, source: str = "") -> SearchSpace:
    """A mapping (a search space file's content) -> `SearchSpace`, checked against the robot."""
    if not isinstance(data, dict):
        raise SpaceError("a search space is a mapping with 'parameters'")
    unknown = set(data) - {"robot", "fixed", "parameters", "constraints", "description"}
    if unknown:
        raise SpaceError(f"unknown entries {sorted(unknown)}", sorted(unknown)[0])
    if data.get("robot", robot.name) != robot.name:
        raise SpaceError(f"this space is for {data['robot']!r}, not {robot.name!r}", "robot")
    raw = data.get("parameters")
    if not isinstance(raw, dict) or not raw:
        raise SpaceError("'parameters' must map gait fields to [low, high]", "parameters")
    parameters = tuple(_parameter(name, bounds, robot) for name, bounds in raw.items())
    fixed = data.get("fixed") or {}
    if not isinstance(fixed, dict):
        raise SpaceError("'fixed' must map gait fields to values", "fixed")
    fixed = gait_module.normalise(fixed)
    for name in fixed:
        if name not in Gait.model_fields or name in {"name", "description"}:
            raise SpaceError(f"fixed: {name!r} is not a gait parameter", name)
        if name in {parameter.name.partition(".")[0] for parameter in parameters}:
            raise SpaceError(f"fixed: {name!r} is also a searched parameter", name)
    constraints = data.get("constraints") or {}
    swing_contact = _number(constraints, "swing_contact", 0.08, 0.0, 1.0)
    tilt = _number(constraints, "tilt", 15.0, 1.0, 60.0)
    return SearchSpace(
        robot.name, parameters, fixed, swing_contact, math.radians(tilt), source or "(mapping)"
    )


def _parameter(name: Any, bounds: Any, robot: Robot) -> Parameter:
    name = gait_module.SYMBOLS.get(str(name), str(name))
    field_name, _, axis = name.partition(".")
    if field_name in _FOOT_FIELDS:
        if axis not in _AXES:
            raise SpaceError(
                f"{name}: a foot is searched by coordinate, {field_name}.x or .y", name
            )
        allowed = (-FOOT_BOUND, FOOT_BOUND)
    elif field_name in BOUNDS and not axis:
        allowed = BOUNDS[field_name][1:3]
        if field_name in _ROBOT_RANGES:
            robot_low, robot_high = getattr(robot.gait_limits, _ROBOT_RANGES[field_name])
            allowed = (max(allowed[0], robot_low), min(allowed[1], robot_high))
    else:
        searchable = sorted(BOUNDS) + [f"{foot}.{axis}" for foot in _FOOT_FIELDS for axis in _AXES]
        raise SpaceError(
            f"{name!r} is not a searchable gait parameter; choose from {', '.join(searchable)}",
            name,
        )
    log = False
    if isinstance(bounds, dict):
        log = bool(bounds.get("log", False))
        bounds = [bounds.get("low"), bounds.get("high")]
    if (
        not isinstance(bounds, list | tuple)
        or len(bounds) != 2
        or not all(isinstance(b, int | float) and math.isfinite(b) for b in bounds)
    ):
        raise SpaceError(f"{name}: bounds must be [low, high] numbers, got {bounds!r}", name)
    low, high = float(bounds[0]), float(bounds[1])
    if not low < high:
        raise SpaceError(f"{name}: low ({low:g}) must be below high ({high:g})", name)
    if low < allowed[0] or high > allowed[1]:
        raise SpaceError(
            f"{name}: [{low:g}, {high:g}] leaves the allowed range "
            f"{allowed[0]:g} to {allowed[1]:g} (the gait's and {robot.name}'s)",
            name,
        )
    if log and low <= 0:
        raise SpaceError(f"{name}: a log scale needs low > 0, got {low:g}", name)
    return Parameter(name, low, high, log)


def _number(data: dict, key: str, default: float, low: float, high: float) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise SpaceError(
            f"constraints.{key} must be a number from {low:g} to {high:g}, got {value!r}", key
        )
    return float(value)
