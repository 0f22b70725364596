"""How does a person calibrate a real robot's servos? Joint by joint, against a reference pose.

What builders of hobby-servo and bus-servo quadrupeds struggle with most is calibration: each
servo reads some offset at the robot file's zero, some are mounted mirrored, and one leg ends
up standing higher than the others. `Guide` takes them through it, with the robot lifted so
its paws hang free:

1. The legs move, within the joints' speed limits, to the **reference pose** (`reference_pose`:
   each joint at an angle easy to see by eye: 0, or a right angle where 0 is out of range).
2. For one joint at a time the person **nudges** it (`nudge`: a fraction of a degree to a few
   degrees) until the leg matches the reference (the studio's 3D view shows it; the command
   line says it in words, `expectation`). Each nudge moves the joint's zero in the servos'
   calibration; the joint's commanded angle stays the reference angle.
3. A **test move** (`test_move`) turns the joint a few degrees positive and back: if the leg
   moved the way `expectation` says a positive turn goes, the direction is right; otherwise
   `confirm(False)` flips it (keeping the leg where it is).
4. When every joint is done, `save` writes the calibration file atomically, and `check`
   stands the robot and compares the four paws' heights where the servos measure the joints.

The guide drives the servos through a `ServoBackend`, so every move is guarded and the
watchdogs stay armed; between a person's inputs the backend holds the pose.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadgait import kinematics
from quadgait.hardware.servos import HardwareError, ServoBackend
from quadgait.robots import Robot
from quadgait.robots.description import Chain

TEST_MOVE = 8.0
"""Degrees the test move turns a joint, positive, and back."""
LIMIT = 20.0
"""° a nudge, or a joint's nudges in all (`Guide.set_offset`), may reach either way: a servo
horn a spline or two off."""
LEVEL = 0.003
"""m: paws whose heights differ by more than this after calibration are reported."""

_ROLES = {
    Chain.ROTATOR_ABDUCTOR_KNEE: ("rotator", "abductor", "knee"),
    Chain.ABDUCTOR_HIP_KNEE: ("abductor", "hip", "knee"),
}


def reference_pose(robot: Robot) -> np.ndarray:
    """The pose calibration matches legs against (12,), rad: each joint at 0 where its range
    allows (legs straight down, in the robot file's zero), else at a right angle (a knee that
    cannot straighten: bent 90° the way it bends)."""
    pose = np.zeros(12)
    lower, upper = robot.joint_array("lower").ravel(), robot.joint_array("upper").ravel()
    for index, (low, high) in enumerate(zip(lower, upper, strict=True)):
        leg = robot.legs[robot.joint_names[index].split("_")[0]]
        bend = float(np.sign(leg.knee)) * np.pi / 2
        for candidate in (0.0, bend, -bend, np.pi / 2, -np.pi / 2):
            if low <= candidate <= high:
                pose[index] = candidate
                break
        else:
            pose[index] = float(np.clip(0.0, low, high))
    return pose


def expectation(robot: Robot, index: int, reference: np.ndarray) -> tuple[str, str]:
    """What a person should see for joint `index` at the reference pose, and which way a
    positive turn moves its paw (worked out from the kinematics, in words)."""
    name = robot.joint_names[index]
    leg_name, joint = name.split("_")[0], index % 3
    leg = robot.legs[leg_name]
    role = _ROLES[robot.chain][joint]
    angle = np.degrees(reference[index])
    angles = reference.reshape(4, 3)[index // 3]
    here = kinematics.forward(leg, angles)
    turned = angles.copy()
    turned[joint] += np.radians(TEST_MOVE)
    moved = kinematics.forward(leg, turned) - here
    axis = int(np.argmax(np.abs(moved)))
    words = (("forward", "back"), ("outward", "inward"), ("up", "down"))[axis]
    # The leg frame (quadgait.posture): x forward (backward for a mirrored leg), y outward, z up.
    sign = moved[axis] * (-1.0 if axis == 0 and leg.mirror_x else 1.0)
    direction = words[0] if sign > 0 else words[1]
    if role == "knee":
        pose = (
            "the lower leg in line with the upper leg"
            if abs(angle) < 1e-6
            else f"the lower leg at {abs(angle):.0f}° to the upper leg"
        )
    elif role == "abductor":
        pose = (
            "the leg hanging straight down, seen from the front"
            if abs(angle) < 1e-6
            else (f"the leg turned {angle:+.0f}° out of the vertical, seen from the front")
        )
    else:
        pose = (
            "the upper leg straight down, seen from the side"
            if abs(angle) < 1e-6
            else (f"the upper leg {angle:+.0f}° from straight down, seen from the side")
        )
    return (
        f"{name} ({role}) at {angle:+.0f}°: {pose}",
        f"a positive turn moves the {leg_name} paw {direction}",
    )


@dataclass
class Step:
    """Where the guide is: the joint being calibrated and what has been done to it."""

    index: int
    nudged: float = 0.0  # rad, in all, this joint
    flipped: bool = False
    confirmed: bool = False


class Guide:
    """Calibrate a real robot's servos joint by joint (this module's docstring).

    The same guide serves the command line (`quadgait calibrate-servos`), its page (`--page`)
    and a running robot (`quadgait robot --backend ...`: the studio's Servos tab, over the
    protocol's `calibrate_servos`); `act` and `report` are the one interface of the last two.
    """

    def __init__(self, robot: Robot, body: ServoBackend, path: str | Path | None = None) -> None:
        self.robot = robot
        self.body = body
        self.servos = body.servos
        self.path = None if path is None else Path(path)  # the calibration file `save` writes
        self.reference = reference_pose(robot)
        self.step = Step(0)
        self.done: list[Step] = []
        self.started = False
        self.saved: Path | None = None
        self.checked = ""  # what the check after saving found
        self._before: object | None = None  # the calibration at `start`, for `cancel`

    def start(self) -> None:
        """Connect (unless a running robot has already) and move to the reference pose within
        the speed limits; a calibration starts afresh from the servos' calibration now."""
        if not self.body.begun:
            self.body.begin(strict=False)
        self._before = self.servos.calibration_state()
        self.step, self.done, self.saved, self.checked = Step(0), [], None, ""
        self.body.move_to(self.reference, seconds=2.0)
        self.started = True

    @property
    def joint(self) -> str:
        return self.robot.joint_names[self.step.index]

    @property
    def finished(self) -> bool:
        return len(self.done) == 12

    def expectation(self) -> tuple[str, str]:
        return expectation(self.robot, self.step.index, self.reference)

    def nudge(self, degrees: float) -> None:
        """Move the joint being calibrated by `degrees` (its zero moves; the commanded angle
        stays the reference)."""
        if not np.isfinite(degrees) or abs(degrees) > LIMIT:
            raise HardwareError(f"a nudge is at most ±{LIMIT:g}°, got {degrees}", field="degrees")
        self._joint_open()
        self.servos.shift_zero(self.step.index, np.radians(degrees))
        self.step.nudged += np.radians(degrees)
        self.body.resend()
        self.body.hold()

    def set_offset(self, degrees: float) -> None:
        """Nudge the joint being calibrated so that its nudges in all are `degrees`."""
        if not np.isfinite(degrees) or abs(degrees) > LIMIT:
            raise HardwareError(
                f"a joint's offset is at most ±{LIMIT:g}°, got {degrees}", field="degrees"
            )
        change = degrees - np.degrees(self.step.nudged)
        if abs(change) >= 0.01:
            self.nudge(change)

    def test_move(self) -> None:
        """Turn the joint `TEST_MOVE` degrees positive, and back, within its speed limit."""
        self._joint_open()
        turned = self.reference.copy()
        turned[self.step.index] += np.radians(TEST_MOVE)
        lower, upper = (
            self.robot.joint_array("lower").ravel(),
            self.robot.joint_array("upper").ravel(),
        )
        if not lower[self.step.index] <= turned[self.step.index] <= upper[self.step.index]:
            turned[self.step.index] -= 2 * np.radians(TEST_MOVE)  # the other way, near a limit
        self.body.move_to(turned, seconds=0.5)
        self.body.move_to(self.reference, seconds=0.5)

    def confirm(self, moved_as_expected: bool) -> None:
        """The test move went the way `expectation` said (or not: the direction flips, the leg
        stays where it is)."""
        self._joint_open()
        if not moved_as_expected:
            self.servos.flip_direction(self.step.index, float(self.reference[self.step.index]))
            self.step.flipped = not self.step.flipped
            self.body.resend()
            self.body.hold()
        self.step.confirmed = True

    def next(self) -> None:
        """This joint is done; on to the next."""
        if self.finished:
            return
        self.done.append(self.step)
        if not self.finished:
            self.step = Step(self.step.index + 1)

    def back(self) -> None:
        """Back to the previous joint (its calibration so far is kept)."""
        if self.done:
            self.step = self.done.pop()

    def save(self, path: str | Path | None = None) -> Path:
        """Write the calibration file atomically (to `path`, by default the guide's), the old
        one kept beside it as FILE.bak."""
        if not self.finished:
            left = 12 - len(self.done)
            raise HardwareError(f"{left} joint(s) left to calibrate before saving", field="action")
        target = Path(path) if path is not None else self.path
        if target is None:
            raise HardwareError("no calibration file to write", field="path")
        if target.exists():
            shutil.copy2(target, target.with_name(target.name + ".bak"))
        self.saved = self.servos.save_calibration(target)
        return self.saved

    def check(self, standing: np.ndarray) -> str:
        """Stand the robot (`standing`, the gait's standing pose) and compare its paws'
        heights from the measured joints; says what it found."""
        self.body.move_to(standing, seconds=2.0)
        measured = self.servos.positions()
        if measured is None:
            return (
                "these servos do not measure their angles, so the paws' heights cannot be "
                "compared here: stand the robot on a flat table and check that all four paws "
                "touch it and the body is level"
            )
        # z is up in every leg frame, from its shoulder: the paw's height in the body frame.
        heights = np.array(
            [
                kinematics.forward(leg, measured.reshape(4, 3)[i])[2] + leg.shoulder[2]
                for i, leg in enumerate(self.robot.legs.values())
            ]
        )
        spread = float(heights.max() - heights.min())
        names = list(self.robot.legs)
        highest = names[int(np.argmax(heights))]
        verdict = "level" if spread <= LEVEL else f"not level: {highest} paw is highest"
        listed = ", ".join(f"{n} {h * 1000:.1f}" for n, h in zip(names, heights, strict=True))
        return f"paw heights (mm, body frame): {listed}; spread {spread * 1000:.1f} mm: {verdict}"

    def cancel(self, standing: np.ndarray) -> None:
        """Give the calibration up: the servos' calibration goes back to what it was at
        `start`, and the robot stands (`standing`)."""
        if self._before is not None:
            self.servos.restore_calibration(self._before)
            self.body.resend()
            self.body.hold()
        self.started = False
        self.body.move_to(standing, seconds=2.0)

    def act(self, action: str, standing: np.ndarray, **fields: object) -> dict:
        """Do what a person asked (`status`, `start`, `nudge` and `offset` with `degrees`,
        `test`, `confirm` with `as_expected`, `next`, `back`, `save`, `cancel`); blocks while
        the servos move. `save` writes the file, stands the robot (`standing`) and compares its
        paws; `save` and `cancel` end the calibration. Returns `report()`; raises
        `HardwareError` (naming the field) for what cannot be done."""
        steps = {
            "status": lambda: None,
            "start": self.start,
            "nudge": lambda: self.nudge(float(fields.get("degrees", 0.0))),  # type: ignore[arg-type]
            "offset": lambda: self.set_offset(float(fields.get("degrees", 0.0))),  # type: ignore[arg-type]
            "test": self.test_move,
            "confirm": lambda: self.confirm(bool(fields.get("as_expected", True))),
            "next": self.next,
            "back": self.back,
            "save": lambda: self._save_and_check(standing),
            "cancel": lambda: self.cancel(standing),
        }
        if action not in steps:
            raise HardwareError(f"action must be one of {', '.join(steps)}", field="action")
        if action not in ("status", "start") and not self.started:
            raise HardwareError(
                "the servo calibration has not started (action start)", field="action"
            )
        steps[action]()
        return self.report()

    def report(self) -> dict:
        """Where the calibration is, for a page to show (JSON's types only)."""
        index = min(self.step.index, 11)
        where, turn = expectation(self.robot, index, self.reference)
        return {
            "started": self.started,
            "finished": self.finished,
            "index": index,
            "joint": self.robot.joint_names[index],
            "done": len(self.done),
            "where": where,
            "turn": turn,
            "nudged": round(float(np.degrees(self.step.nudged)), 3),
            "flipped": self.step.flipped,
            "confirmed": self.step.confirmed,
            "reference": [round(float(angle), 6) for angle in self.reference],
            "file": None if self.path is None else str(self.path.resolve()),
            "saved": None if self.saved is None else str(self.saved.resolve()),
            "check": self.checked or None,
            "feedback": bool(self.servos.feedback),
        }

    def close(self) -> None:
        self.body.close()

    def _save_and_check(self, standing: np.ndarray) -> None:
        self.save()
        self.checked = self.check(standing)
        self.started = False

    def _joint_open(self) -> None:
        if self.finished:
            raise HardwareError(
                "all twelve joints are done: save, or go back to a joint", field="action"
            )
