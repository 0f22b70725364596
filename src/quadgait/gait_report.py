"""What can this gait do on this robot? The figures `quadgait gait show` reports, as data.

For one gait on one robot: each leg's phase offset (Fig. 3), its longest forward step (Fig. 7),
the largest command the step limits allow in each direction, the speed the joint speed limits
allow a stance paw (`speed_limit.stance_speed_limit`), and, at the largest forward command, how
far the motion engine's rate-limited targets depart from the designed path
(`plots.commanded_stroke`). Plain numbers and lists: the report serialises with `json.dumps`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadgait.feasibility import largest_command, step_limits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.plots import commanded_stroke
from quadgait.robots import LEG_NAMES, Robot
from quadgait.speed_limit import stance_speed_limit

DIRECTIONS = ("forward", "backward", "sideways", "turn")
"""The directions reported (names from `quadgait.command.DIRECTIONS`, the paper's signs)."""
UNITS = {"forward": "m_s", "backward": "m_s", "sideways": "m_s", "turn": "rad_s"}


def _per_leg(values: np.ndarray) -> dict[str, Any]:
    return dict(zip(LEG_NAMES, values.tolist(), strict=True))


def gait_report(robot: Robot, gait: Gait) -> dict[str, Any]:
    """The gait, its leg timing, step limits, top commands and the commanded path at top speed.

    Keys: `gait` (its fields), `robot` (name), `leg_phase_offsets` (periods),
    `max_step_forward_m` (per leg), `largest_command` and `stance_speed_limit` (per direction,
    `forward_m_s`, ..., `turn_rad_s`), `commanded_at_largest_forward` (the command, and per leg in
    mm the stance path's largest departure from the designed one, the lift height and the
    designed lift height).
    """
    arrays = GaitArrays.of(robot, [gait])
    limits = step_limits(robot, arrays)
    top = {
        name: float(np.abs(largest_command(arrays, limits, name)[0]).max()) for name in DIRECTIONS
    }
    physical = {name: float(stance_speed_limit(robot, arrays, name)[0]) for name in DIRECTIONS}
    # What the engine really commands at the top forward speed, through its servo rate limit.
    forward = largest_command(arrays, limits, "forward")[0]
    commanded = commanded_stroke(robot, gait, forward)
    return {
        "gait": gait.model_dump(mode="json"),
        "robot": robot.name,
        "leg_phase_offsets": _per_leg(gait.leg_phase_offsets),
        "max_step_forward_m": _per_leg(limits.length[0, :, 0].round(5)),
        "largest_command": {f"{name}_{UNITS[name]}": top[name] for name in DIRECTIONS},
        "stance_speed_limit": {f"{name}_{UNITS[name]}": physical[name] for name in DIRECTIONS},
        "commanded_at_largest_forward": {
            "command": forward.round(5).tolist(),
            "stance_departure_mm": _per_leg((commanded.stance_departure * 1000).round(2)),
            "lift_height_mm": _per_leg((commanded.lift * 1000).round(2)),
            "designed_lift_height_mm": _per_leg((arrays.lift[0] * 1000).round(2)),
        },
    }
