"""Which gait parameters can be set in the studio, in which units, over which range?

One `Parameter` per slider: the paper's symbol and name, the display unit (lengths in mm,
the way the paper gives them) and the range the slider offers. Each range is the one the robot
accepts (`accepted_range`): the gait format's bounds (`gait.BOUNDS`), narrowed by the robot's
gait limits where it has them (FH, BH, FrontZ, BackZ, period; the robot sends its own in its
`hello` reply), so the page never shows a value other than the robot's. The foot positions
are the exception: the format allows ±0.5 m, far beyond any leg, so their sliders span what a
leg can reach and widen when the robot has a foot beyond (`ControlPanel.show`). The robot may
still refuse a combination (a paw it cannot reach), and the studio says why, in the page's
units (`refusal_text`). After the paper's parameters come quadgait's own: the trapezoid swing's
rise, fall and lead, and the share of the step limit a gait uses. The two choices, stroke shape
and step limit, are dropdowns (`panel`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from quadgait.gait import BOUNDS, FOOT_BOUND, ROBOT_LIMITS, Gait
from quadgait.robots import GaitLimits, Robot

FOOT_REACH_SHARE = 0.5
"""Foot positions offered: ± this share of the leg's length (l2 + l3) from the shoulder."""
COMMAND_RANGES = {"vx": (-0.4, 0.4, 0.01), "vy": (-0.3, 0.3, 0.01), "wz": (-3.0, 3.0, 0.05)}
"""Drive sliders: low, high, step (m/s, m/s, rad/s). The robot accepts far more (±10 m/s,
`command.COMMAND_BOUNDS`, sanity bounds) and scales any command into its step limits; these
span what a gait walks, so that a slider can be dragged. A typed value beyond is brought to the
slider's end and the page says so (`ControlPanel`): what the page shows is what the robot has."""

BOX_CHARACTERS = 6
"""What the number box beside a slider shows whole ("134.03", "-0.125"; viser's large controls)."""


@dataclass(frozen=True)
class Parameter:
    """One slider: gait field (and foot coordinate), label, display scale and range."""

    field: str
    label: str
    low: float
    high: float
    step: float
    scale: float = 1.0  # display value = SI value × scale
    coordinate: int | None = None  # for foot positions: 0 = x forward, 1 = y outward
    hint: str = ""
    unit: str = ""  # the display unit, as the label ends ("mm", "s", "ms"; "" for a share)

    def places(self, value: float) -> int:
        """The decimals its number box shows `value` (display units) with, so that it shows
        whole (`BOX_CHARACTERS`): 0.01 mm or ms, 0.001 of anything else (1 ms of the period),
        fewer for a long number (-123.5 mm). Set on the box with each value: viser otherwise
        keeps the first value's digits (a period of 0.18 would show every later one to 0.01)."""
        decimals = 2 if self.unit in ("mm", "ms") else 3
        whole = len(f"{value:.0f}")  # the sign and the digits before the point
        return max(0, min(decimals, BOX_CHARACTERS - 1 - whole))

    def shown(self, gait: Gait) -> float:
        """The gait's value in display units, rounded as its box shows it (`places`)."""
        value = getattr(gait, self.field)
        if self.coordinate is not None:
            value = value[self.coordinate]
        value = value * self.scale
        return round(value, self.places(value))


def with_limits(robot: Robot, limits: dict[str, Any] | None) -> Robot:
    """The robot with the gait limits it applies itself (its `hello` reply's `limits`), where
    it says them: the page's ranges are then the robot's, whatever the file here says."""
    if limits is None:
        return robot
    return robot.model_copy(update={"gait_limits": GaitLimits.model_validate(limits)})


def accepted_range(field: str, robot: Robot) -> tuple[float, float]:
    """The lowest and highest value of gait `field` the robot accepts, SI units."""
    _, low, high, _ = BOUNDS[field]
    if field in ROBOT_LIMITS:
        robot_low, robot_high = getattr(robot.gait_limits, ROBOT_LIMITS[field])
        low, high = max(low, robot_low), min(high, robot_high)
    return low, high


def parameters(robot: Robot) -> list[Parameter]:
    """The sliders for this robot: the paper's parameters in its order (§5), then quadgait's."""
    # Long, but a table: one entry per slider, in the order the page shows them.
    mm = 1000.0

    def shown(field: str, scale: float = 1.0) -> tuple[float, float]:
        low, high = accepted_range(field, robot)
        return round(low * scale, 9), round(high * scale, 9)

    leg = max(robot.legs.values(), key=lambda leg: leg.l2 + leg.l3)
    foot = round(min(FOOT_REACH_SHARE * (leg.l2 + leg.l3), FOOT_BOUND) * mm)
    unit_hint = "range from the robot"
    listed = [
        Parameter(
            "front_height",
            "FH front height mm",
            *shown("front_height", mm),
            1.0,
            mm,
            hint=unit_hint,
            unit="mm",
        ),
        Parameter(
            "back_height",
            "BH rear height mm",
            *shown("back_height", mm),
            1.0,
            mm,
            hint=unit_hint,
            unit="mm",
        ),
        Parameter(
            "power_ratio",
            "β power ratio",
            *shown("power_ratio"),
            0.01,
            hint="fraction of the period each paw is on the floor",
        ),
        Parameter(
            "diagonal_phase",
            "φ diagonal phase",
            *shown("diagonal_phase"),
            0.01,
            hint="phase from the front-left to the rear-right leg",
        ),
        Parameter(
            "left_right_phase",
            "α left–right phase",
            *shown("left_right_phase"),
            0.01,
            hint="phase from each left leg to the right leg beside it",
        ),
        Parameter(
            "period",
            "period s",
            *shown("period"),
            0.01,
            hint="duration of one stroke, s",
            unit="s",
        ),
        Parameter(
            "front_lift",
            "FrontZ front lift mm",
            *shown("front_lift", mm),
            0.5,
            mm,
            hint=unit_hint,
            unit="mm",
        ),
        Parameter(
            "back_lift",
            "BackZ rear lift mm",
            *shown("back_lift", mm),
            0.5,
            mm,
            hint=unit_hint,
            unit="mm",
        ),
    ]
    for field, name in (("front_foot", "front"), ("back_foot", "rear")):
        listed.append(
            Parameter(
                field,
                f"{name} foot x mm",
                -foot,
                foot,
                0.5,
                mm,
                0,
                hint=f"{name} paws' stroke centre, forward of the shoulder",
                unit="mm",
            )
        )
        listed.append(
            Parameter(
                field,
                f"{name} foot y mm",
                -foot,
                foot,
                0.5,
                mm,
                1,
                hint=f"{name} paws' stroke centre, outward of the shoulder",
                unit="mm",
            )
        )
    trapezoid_only = "shapes the trapezoid swing only"
    for field, label, hint in (
        (
            "swing_rise",
            "swing rise (share of swing)",
            "share of the swing spent rising to full lift",
        ),
        (
            "swing_fall",
            "swing fall (share of swing)",
            "share of the swing spent coming down from it",
        ),
        (
            "swing_lead",
            "swing lead (share of swing)",
            "how early the paw starts rising, before lift-off, as a share of the swing's time",
        ),
    ):
        listed.append(
            Parameter(field, label, *shown(field), 0.01, hint=f"{hint}; {trapezoid_only}")
        )
    for field, name in (("front_lead", "front"), ("back_lead", "rear")):
        listed.append(
            Parameter(
                field,
                f"{name} target lead ms",
                *shown(field, 1000.0),
                1.0,
                1000.0,
                hint=f"the engine commands the {name} paws where their stroke will be this much "
                "later, making up for the servos' lag (stance and swing keep the clock)",
                unit="ms",
            )
        )
    listed.append(
        Parameter(
            "step_fraction",
            "step fraction (share of step limit)",
            *shown("step_fraction"),
            0.01,
            hint="share of its step limit the gait uses at most (1: all of it)",
        )
    )
    listed.append(
        Parameter(
            "side_scale",
            "side scale (of step fraction)",
            *shown("side_scale"),
            0.01,
            hint="sideways the gait uses step fraction × this of its step limit (at most all)",
        )
    )
    listed.append(
        Parameter(
            "turn_scale",
            "turn scale (of step fraction)",
            *shown("turn_scale"),
            0.01,
            hint="turning the gait uses this many times the share it translates on "
            "(never past the legs' whole reach)",
        )
    )
    return listed


# -- a refusal in the page's words -----------------------------------------------------------------

_NUMBER = r"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?"
_HEADER = re.compile(r"^(gait '[^']*' does not suit \S+|invalid gait):\s*\n|^gait '[^']*': ")
_GOT = re.compile(r"\s*\(got [^)]*\)")  # the value asked, in SI units: the text starts with it


def describe(robot: Robot, field: str, value: Any) -> str:
    """A gait field's value as the page shows it: "FH front height 150 mm", "β power ratio 0.99"."""
    sliders = [p for p in parameters(robot) if p.field == field]
    if not sliders:  # a choice (stroke, step limit) or the name
        return f"{field} {value}"
    if sliders[0].coordinate is None:
        slider = sliders[0]
        name = slider.label.removesuffix(f" {slider.unit}") if slider.unit else slider.label
        shown = round(float(value) * slider.scale, 6)
        return f"{name} {shown:g}{f' {slider.unit}' if slider.unit else ''}"
    x, y = (round(float(coordinate) * 1000.0, 6) for coordinate in value)
    return f"{sliders[0].label.split(' x ')[0]} x {x:g} mm, y {y:g} mm"


def in_page_units(text: str, milliseconds: bool = False) -> str:
    """The robot's words with its metres in mm (and, for a target lead, seconds in ms)."""

    def scaled(unit: str, scale: float, shown: str):
        def replace(match: re.Match) -> str:
            numbers = [round(float(number) * scale, 6) for number in match.group(1, 2) if number]
            return " to ".join(f"{number:g}" for number in numbers) + f" {shown}"

        return re.compile(rf"(?<![\w.])({_NUMBER})(?: to ({_NUMBER}))? {unit}(?![\w/])"), replace

    pattern, replace = scaled("m", 1000.0, "mm")
    text = pattern.sub(replace, text)
    if milliseconds:
        pattern, replace = scaled("s", 1000.0, "ms")
        text = pattern.sub(replace, text)
    return text


def refusal_text(robot: Robot, asked: dict[str, Any], field: str | None, message: str) -> str:
    """A refusal of the gait change `asked` (fields, SI units) for the page, in its units.

    The robot names the first offending field where it can (a combination it cannot walk
    names none, "gait"); the text starts with that field as the page shows it (or with every
    field asked) and goes on with the robot's reason, its metres in mm.
    """
    fields = [field] if field in asked else list(asked)
    asked_text = ", ".join(describe(robot, name, asked[name]) for name in fields)
    reason = in_page_words(message, milliseconds=field in ("front_lead", "back_lead"))
    return f"{asked_text}: {reason}" if asked_text else reason


def in_page_words(message: str, milliseconds: bool = False) -> str:
    """The robot's reason on one line, without its heading ("gait 'x' does not suit y:") or
    the value in SI units, its metres in mm (`in_page_units`)."""
    reason = _GOT.sub("", _HEADER.sub("", message.strip())).strip()
    reason = "; ".join(line.strip() for line in reason.splitlines() if line.strip())
    return in_page_units(reason, milliseconds)
