"""The servo calibration guide (`quadgait.hardware.servo_guide`, `quadgait calibrate-servos`),
run by a scripted person on servos whose zeros and directions are wrong: at the end the
calibration it writes puts every joint where it is commanded."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from quadgait import robots
from quadgait.calibrate_servos.command import guide_in_text
from quadgait.hardware import ServoBackend, Servos
from quadgait.hardware.servo_guide import Guide, expectation, reference_pose

ROBOT = robots.load("go1")


class MiscalibratedServos(Servos):
    """Servos whose true zeros and directions differ from their calibration's.

    A servo at value s (rad) puts its joint at the physical angle p = d_true · (s − z_true); the
    calibration sends s = d · a + z for a commanded angle a and reads back a = d · (s − z).
    """

    feedback = True

    def __init__(self, true_zero: np.ndarray, true_direction: np.ndarray, start: np.ndarray):
        self.true_zero, self.true_direction = true_zero, true_direction
        self.zero, self.direction = np.zeros(12), np.ones(12)
        self.value = true_direction * start + true_zero  # the joints stand at `start`
        self.physical_log: list[np.ndarray] = []
        self.limp_count = 0

    def physical(self) -> np.ndarray:
        return self.true_direction * (self.value - self.true_zero)

    def open(self) -> None: ...

    def arm_watchdog(self, timeout: float) -> str:
        return "none (a test)"

    def send(self, angles: np.ndarray) -> None:
        self.value = self.direction * angles + self.zero
        self.physical_log.append(self.physical())

    def positions(self) -> np.ndarray:
        return self.direction * (self.value - self.zero)

    def limp(self) -> None:
        self.limp_count += 1

    def shift_zero(self, joint: int, radians: float) -> None:
        self.zero[joint] += self.direction[joint] * radians

    def flip_direction(self, joint: int, at: float) -> None:
        self.zero[joint] += 2 * self.direction[joint] * at
        self.direction[joint] *= -1

    def save_calibration(self, path: Path) -> Path:
        path.write_text(
            json.dumps({"zero": self.zero.tolist(), "direction": self.direction.tolist()})
        )
        return path

    def calibration_state(self) -> object:
        return self.zero.copy(), self.direction.copy()

    def restore_calibration(self, state: object) -> None:
        zero, direction = state
        self.zero, self.direction = zero.copy(), direction.copy()


class Person:
    """Looks at the leg (the physical angles), tests each joint first, nudges it onto the
    reference (5° at a time at most, to the nearest 0.1°), and says truthfully which way the
    test move went."""

    def __init__(self, servos: MiscalibratedServos, guide_reference: np.ndarray) -> None:
        self.servos, self.reference = servos, guide_reference
        self.joint = 0
        self.tested: set[int] = set()
        self.test_start = 0
        self.prompts: list[str] = []

    def ask(self, prompt: str) -> str:
        self.prompts.append(prompt)
        joint = ROBOT.joint_names.index(prompt.split(">")[0]) if ">" in prompt else self.joint
        self.joint = joint
        if "Did the joint turn" in prompt:
            moved = np.array(self.servos.physical_log[self.test_start :])[:, joint]
            went_positive = moved.max() - moved[0] > abs(moved.min() - moved[0])
            return "y" if went_positive else "n"
        if joint not in self.tested:
            self.tested.add(joint)
            self.test_start = len(self.servos.physical_log)
            return "t"
        error = np.degrees(self.reference[joint] - self.servos.physical()[joint])
        if abs(error) > 0.1:
            return f"{np.clip(error, -5, 5):+.2f}"  # a few degrees at a time
        return "n"


def test_a_person_following_the_guide_leaves_every_joint_where_it_is_commanded(tmp_path):
    rng = np.random.default_rng(7)
    true_zero = np.radians(rng.uniform(-12, 12, size=12))  # servo horns a spline off, or two
    true_direction = np.where(rng.random(12) < 0.3, -1.0, 1.0)  # some mounted mirrored
    true_direction[1] = -1.0
    reference = reference_pose(ROBOT)
    servos = MiscalibratedServos(true_zero, true_direction, start=reference)
    body = ServoBackend(ROBOT, servos, sleep=lambda _: None)
    person = Person(servos, reference)
    said: list[str] = []
    path = tmp_path / "servos.json"
    assert guide_in_text(Guide(ROBOT, body, path), ask=person.ask, say=said.append) == 0

    written = json.loads(path.read_text())
    np.testing.assert_array_equal(written["direction"], true_direction)
    np.testing.assert_allclose(written["zero"], true_zero, atol=np.radians(0.11))
    # Each joint was described in words before it was asked for, in the robot's order.
    asked = [text for text in said if text.startswith("\n[")]
    assert len(asked) == 12
    assert all(name in text for name, text in zip(ROBOT.joint_names, asked, strict=True))
    assert any("paw heights" in text and "level" in text for text in said), said[-3:]
    assert servos.limp_count == 1  # the guide ends lying down, limp


def test_quitting_writes_nothing_and_leaves_the_servos_limp(tmp_path):
    reference = reference_pose(ROBOT)
    servos = MiscalibratedServos(np.zeros(12), np.ones(12), start=reference)
    body = ServoBackend(ROBOT, servos, sleep=lambda _: None)
    answers = iter(["+2", "+nan", "+40", "q"])
    said: list[str] = []
    status = guide_in_text(
        Guide(ROBOT, body, tmp_path / "s.json"), lambda _: next(answers), said.append
    )
    assert status == 130 and not (tmp_path / "s.json").exists()
    assert servos.limp_count == 1
    refusals = [text for text in said if "at most ±20°" in text]
    assert len(refusals) == 2  # NaN and 40° refused with the allowed range; the robot went on


@pytest.mark.parametrize("name", ["ers210", "go1"])
def test_the_reference_pose_is_within_range_and_each_joint_is_described(name):
    robot = robots.load(name)
    pose = reference_pose(robot)
    lower, upper = robot.joint_array("lower").ravel(), robot.joint_array("upper").ravel()
    assert np.all((pose >= lower) & (pose <= upper))
    for index in range(12):
        where, turn = expectation(robot, index, pose)
        assert where.startswith(robot.joint_names[index])
        assert turn.split()[-1] in {"forward", "back", "outward", "inward", "up", "down"}
    # The abductors open the legs outward on both sides (the robot files' sign convention).
    assert all(
        "outward" in expectation(robot, i, pose)[1]
        for i in range(12)
        if "abductor" in robot.joint_names[i]
    )
