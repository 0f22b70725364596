"""Which fixed motions does the robot play over the link, and is a given one valid for it?

`MotionShelf` lists the motions shipped for the robot (`list_motions`) and turns a
`play_motion` request into a checked motion off the control loop (`prepare`): a shipped name is
looked up among the robot's shipped motions only (never a path on the robot), a motion file's
content goes through `quadgait.motion.parse`, the one validation layer of motion files. A
refusal is a `ProtocolError` naming the field: `name`, or `motion.` and the file's own field
(`motion.poses.1.joints.fl_knee`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgait import motion as motion_module
from quadgait.link import protocol
from quadgait.motion import Motion, MotionError
from quadgait.robots import Robot


@dataclass(frozen=True)
class PreparedMotion:
    """A motion checked for the robot, with its key poses as joint angles (K, 12)."""

    motion: Motion
    angles: np.ndarray


class MotionShelf:
    """The robot's shipped motions, loaded once."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.motions = {
            path.stem: motion_module.load(path, robot)
            for path in motion_module.motion_files(robot.name)
        }

    def listing(self) -> dict[str, Any]:
        """The `list_motions` reply's fields."""
        return {
            "motions": [
                {
                    "name": name,
                    "seconds": motion.duration,
                    "poses": len(motion.poses),
                    "description": motion.description,
                }
                for name, motion in self.motions.items()
            ]
        }

    def prepare(self, fields: dict[str, Any]) -> PreparedMotion:
        """A `play_motion` request's fields (`name` or `motion`, checked by the codec) -> the
        motion to play; `ProtocolError` (`invalid_motion`) naming the field otherwise."""
        if "name" in fields:
            name = fields["name"]
            if name not in self.motions:
                shipped = ", ".join(self.motions) or "none"
                raise protocol.ProtocolError(
                    "invalid_motion",
                    f"no motion {name!r} is shipped for {self.robot.name}; shipped: {shipped} "
                    "(or send a motion file's content as `motion`)",
                    "name",
                )
            motion = self.motions[name]
        else:
            try:
                motion = motion_module.parse(fields["motion"], self.robot)
            except MotionError as error:
                field = f"motion.{error.field}" if error.field else "motion"
                raise protocol.ProtocolError("invalid_motion", str(error), field) from None
        try:
            angles = motion_module.key_angles(motion, self.robot)
        except MotionError as error:  # pragma: no cover - parse with the robot checked these
            raise protocol.ProtocolError("invalid_motion", str(error), "motion") from None
        return PreparedMotion(motion, angles)
