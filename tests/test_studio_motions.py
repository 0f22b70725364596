"""The studio's key-pose editor without a browser: what it makes is a motion the robot takes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadgait import motion, robots
from quadgait.motion import MotionError
from quadgait.studio.motions import MotionDraft

ERS210 = robots.load("ers210")


def test_a_draft_of_two_key_poses_is_a_checked_motion_that_loads_back():
    draft = MotionDraft(ERS210)
    sitting = motion.key_angles(motion.resolve("sit", ERS210), ERS210)[-1]
    draft.add(1.0, sitting)
    bent = sitting.copy()
    bent[2] += math.radians(10)
    draft.add(0.5, bent)
    made = draft.motion("  ", "cubic")
    assert made.name == "custom" and made.interpolation == "cubic"
    assert [pose.time for pose in made.poses] == [1.0, 1.5]
    assert np.allclose(motion.key_angles(made, ERS210), [sitting, bent], atol=1e-6)
    again = MotionDraft(ERS210)
    again.load(motion.parse(made.model_dump(mode="json"), ERS210))
    assert [time for time, _ in again.poses] == [1.0, 1.5]
    assert "fl_knee +10°" in again.describe()


def test_a_draft_the_robot_would_refuse_says_which_key_pose_and_joint():
    draft = MotionDraft(ERS210)
    with pytest.raises(MotionError, match="no key pose"):
        draft.motion("empty", "linear")
    with pytest.raises(MotionError, match="positive time"):
        draft.add(0.0, np.zeros(12))
    angles = np.zeros(12)
    angles[2] = math.radians(170)  # past the knee's range
    draft.add(1.0, angles)
    with pytest.raises(MotionError) as refused:
        draft.motion("bent", "linear")
    assert "fl_knee" in str(refused.value) and "key pose 0" in str(refused.value)
    draft.delete_last()
    assert draft.poses == []


def test_a_key_pose_moves_in_time_between_its_neighbours_only():
    draft = MotionDraft(ERS210)
    for _ in range(3):
        draft.add(1.0, np.zeros(12))
    bent = np.zeros(12)
    bent[2] = 0.5
    draft.edit(1, 1.5, bent)
    assert [time for time, _ in draft.poses] == [1.0, 1.5, 3.0]
    assert draft.poses[1][1][2] == 0.5
    for index, time in ((1, 3.0), (1, 0.9), (0, 0.0), (2, float("nan"))):
        with pytest.raises(MotionError, match=f"key pose {index + 1}"):
            draft.edit(index, time, bent)
    with pytest.raises(MotionError, match="no key pose 4"):
        draft.edit(3, 4.0, bent)
    assert [time for time, _ in draft.poses] == [1.0, 1.5, 3.0]  # refused: nothing changed


def test_any_key_pose_can_be_deleted_and_the_later_ones_keep_their_times():
    draft = MotionDraft(ERS210)
    sitting = motion.key_angles(motion.resolve("sit", ERS210), ERS210)[-1]
    standing = motion.key_angles(motion.resolve("stand", ERS210), ERS210)[-1]
    for angles in (sitting, standing, sitting):
        draft.add(1.0, angles)
    draft.delete(1)  # the middle one
    assert [time for time, _ in draft.poses] == [1.0, 3.0]
    np.testing.assert_array_equal(draft.poses[1][1], sitting)
    with pytest.raises(MotionError, match="no key pose 3: the motion has 2"):
        draft.delete(2)
    assert len(draft.motion("two", "linear").poses) == 2
