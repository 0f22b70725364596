"""The body's posture and its angles."""

from __future__ import annotations

import numpy as np

from quadgait.posture import quaternion, yaw_roll_pitch


def test_quaternion_inverts_yaw_roll_pitch():
    rng = np.random.default_rng(3)
    yaw, pitch, roll = rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)
    found = yaw_roll_pitch(quaternion(yaw, pitch, roll))
    np.testing.assert_allclose(np.stack(found), np.stack((yaw, roll, pitch)), atol=1e-12)


def test_level_frame_takes_leg_frame_paws_back_where_they_were():
    from quadgait import gait, robots
    from quadgait.gait_arrays import GaitArrays

    robot = robots.load("ers210")
    posture = GaitArrays.of(robot, [gait.preset("trot"), gait.preset("ers210-trot")]).posture
    paws = posture.neutral[:, None] + np.random.default_rng(4).normal(0, 0.02, (2, 5, 4, 3))
    in_legs = posture.leg_frame(paws)
    assert not np.allclose(in_legs, paws)  # a real change of frame, mirrored and pitched
    np.testing.assert_allclose(posture.level_frame(in_legs), paws, atol=1e-12)
