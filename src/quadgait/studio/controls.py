"""Which gait parameters can be set in the studio, in which units, over which range?

One `Parameter` per slider: the paper's symbol and name, the display unit (lengths in mm,
the way the paper gives them) and the range the slider offers. The ranges are the robot's
where its file has them (FH, BH, FrontZ, BackZ, period) and the gait's own bounds otherwise,
so a slider never offers a value the file format itself refuses; the robot may still refuse a
combination (a paw it cannot reach), and the studio shows why. After the paper's parameters
come quadgait's own: the trapezoid swing's rise, fall and lead, and the share of the step
limit a gait uses. The two choices, stroke shape and step limit, are dropdowns (`app`).
"""

from __future__ import annotations

from dataclasses import dataclass

from quadgait.gait import BOUNDS, FOOT_BOUND, Gait
from quadgait.robots import Robot

FOOT_REACH_SHARE = 0.5
"""Foot positions offered: ± this share of the leg's length (l2 + l3) from the shoulder."""
COMMAND_RANGES = {"vx": (-0.4, 0.4, 0.01), "vy": (-0.3, 0.3, 0.01), "wz": (-3.0, 3.0, 0.05)}
"""Drive sliders: low, high, step (m/s, m/s, rad/s); the step limits clip what a gait can do."""
KEY_STEPS = {"vx": 0.05, "vy": 0.05, "wz": 0.25}
"""How much one key press changes each command."""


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

    def shown(self, gait: Gait) -> float:
        """The gait's value in display units (rounded to 1 µm or 1e-6)."""
        value = getattr(gait, self.field)
        if self.coordinate is not None:
            value = value[self.coordinate]
        return round(value * self.scale, 6)


def parameters(robot: Robot) -> list[Parameter]:
    """The sliders for this robot: the paper's parameters in its order (§5), then quadgait's."""
    # Long, but a table: one entry per slider, in the order the page shows them.
    limits = robot.gait_limits
    mm = 1000.0
    height = (limits.height[0] * mm, limits.height[1] * mm)
    lift = (limits.lift[0] * mm, limits.lift[1] * mm)
    leg = max(robot.legs.values(), key=lambda leg: leg.l2 + leg.l3)
    foot = round(min(FOOT_REACH_SHARE * (leg.l2 + leg.l3), FOOT_BOUND) * mm)
    unit_hint = "range from the robot file"
    listed = [
        Parameter("front_height", "FH front height mm", *height, 1.0, mm, hint=unit_hint),
        Parameter("back_height", "BH rear height mm", *height, 1.0, mm, hint=unit_hint),
        Parameter(
            "power_ratio",
            "β power ratio",
            0.05,
            0.95,
            0.01,
            hint="fraction of the period each paw is on the floor",
        ),
        Parameter(
            "diagonal_phase",
            "φ diagonal phase",
            *BOUNDS["diagonal_phase"][1:3],
            0.01,
            hint="phase from the front-left to the rear-right leg",
        ),
        Parameter(
            "left_right_phase",
            "α left–right phase",
            *BOUNDS["left_right_phase"][1:3],
            0.01,
            hint="phase from each left leg to the right leg beside it",
        ),
        Parameter("period", "period s", *limits.period, 0.01, hint="duration of one stroke, s"),
        Parameter("front_lift", "FrontZ front lift mm", *lift, 0.5, mm, hint=unit_hint),
        Parameter("back_lift", "BackZ rear lift mm", *lift, 0.5, mm, hint=unit_hint),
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
            Parameter(field, label, *BOUNDS[field][1:3], 0.01, hint=f"{hint}; {trapezoid_only}")
        )
    for field, name in (("front_lead", "front"), ("back_lead", "rear")):
        low, high = BOUNDS[field][1:3]
        listed.append(
            Parameter(
                field,
                f"{name} target lead ms",
                low * 1000.0,
                high * 1000.0,
                1.0,
                1000.0,
                hint=f"the engine commands the {name} paws where their stroke will be this much "
                "later, making up for the servos' lag (stance and swing keep the clock)",
            )
        )
    listed.append(
        Parameter(
            "step_fraction",
            "step fraction (share of step limit)",
            *BOUNDS["step_fraction"][1:3],
            0.01,
            hint="share of its step limit the gait uses at most (1: all of it)",
        )
    )
    return listed
