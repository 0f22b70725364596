"""Dead reckoning of the walk command (paper §8)."""

from __future__ import annotations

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
