"""Dead reckoning of the walk command (paper §8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadgait.odometry import dead_reckoning


def test_dead_reckoning_follows_a_constant_turn():
    # 0.1 m/s forward while turning at 0.5 rad/s: a circle of radius 0.2 m about (0, 0.2).
    pose = (0.0, 0.0, 0.0)
    for _ in range(250):
        pose = dead_reckoning(pose, (0.1, 0.0, 0.5), 0.008)
    yaw = 0.5 * 2.0
    assert pose == pytest.approx((0.2 * np.sin(yaw), 0.2 * (1 - np.cos(yaw)), yaw), abs=2e-7)


def test_odometry_integrates_the_velocity_the_calibration_says_the_body_makes():
    from quadgait.calibration import Calibration
    from quadgait.odometry import Odometry

    slow_and_drifting = Calibration(
        coefficients=((0.5, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0.1))  # half speed, 0.1 rad/s left
    )
    plain, calibrated = Odometry(), Odometry(slow_and_drifting)
    for _ in range(125):  # one second of 8 ms frames at 0.2 m/s forward
        plain.step((0.2, 0.0, 0.0), 0.008)
        calibrated.step((0.2, 0.0, 0.0), 0.008)
    assert plain.pose == pytest.approx((0.2, 0.0, 0.0))
    assert calibrated.pose[2] == pytest.approx(0.1)
    assert math.hypot(*calibrated.pose[:2]) == pytest.approx(0.1, rel=1e-3)  # a gentle arc
    calibrated.reset()
    assert calibrated.pose == (0.0, 0.0, 0.0)
