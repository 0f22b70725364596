"""What may a walk command be? The command, its bounds and their one check.

A walk command (vx, vy, wz) is m/s forward, m/s left and rad/s counter-clockwise, as a ROS
Twist. `COMMAND_BOUNDS` is the one table of what is accepted, and `check_field` the one check of
it: `Command`, the motion engine (`quadgait.engine`), the robot's protocol
(`quadgait.link.protocol`) and the studio's drive sliders (inside these bounds, by test) all use
them. The bounds are sanity bounds only: the step limits (`quadgait.feasibility`) decide what a
robot can really do, and scale a larger command down.

This module imports nothing heavier than the standard library (no NumPy): the protocol client
loads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple


class Bound(NamedTuple):
    """The largest magnitude accepted for one command field, and its unit."""

    limit: float
    unit: str


COMMAND_BOUNDS: dict[str, Bound] = {
    "vx": Bound(10.0, "m/s"),
    "vy": Bound(10.0, "m/s"),
    "wz": Bound(50.0, "rad/s"),
}
"""Each command field accepted from -limit to +limit."""

DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "forward": (1.0, 0.0, 0.0),
    "backward": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
    "sideways": (0.0, -1.0, 0.0),  # the paper's positive sideways is to the right
    "turn": (0.0, 0.0, -1.0),  # the paper's positive turn is to the right (clockwise)
    "turn_left": (0.0, 0.0, 1.0),
}
"""Named directions of travel, as unit (vx, vy, wz) commands."""


class CommandError(ValueError):
    """A walk command field is not a finite number within its bound; `field` names it."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


def check_field(field: str, value: object) -> float:
    """`value` of command field `field` as a float, if it is a finite number within its bound.

    Raises `CommandError` naming the field otherwise (a bool is not a number here).
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CommandError(f"{field} must be a number, got {value!r}", field)
    bound = COMMAND_BOUNDS[field].limit
    if not (math.isfinite(value) and abs(value) <= bound):
        raise CommandError(f"{field} = {value!r} is outside -{bound:g} to {bound:g}", field)
    return float(value)


def unit_command(direction: str | tuple[float, ...]) -> tuple[float, ...]:
    """A direction of travel as a unit command: a name from `DIRECTIONS`, or the command itself."""
    if not isinstance(direction, str):
        return tuple(direction)
    if direction not in DIRECTIONS:
        raise ValueError(f"unknown direction {direction!r}; choose from {', '.join(DIRECTIONS)}")
    return DIRECTIONS[direction]


@dataclass(frozen=True)
class Command:
    """A walk command: vx, vy in m/s (forward, left), wz in rad/s (counter-clockwise)."""

    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0

    def __post_init__(self) -> None:
        for field in COMMAND_BOUNDS:
            check_field(field, getattr(self, field))

    @classmethod
    def from_paper(cls, forward: float, right: float, turn_right: float) -> Command:
        """The paper's convention: forward, right sideways and right turn positive (§6)."""
        return cls(forward, -right, -turn_right)

    def as_array(self):
        """(vx, vy, wz) as a NumPy array (3,)."""
        import numpy as np  # here, not at the top: the protocol client loads this module

        return np.array([self.vx, self.vy, self.wz])
