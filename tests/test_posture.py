"""The body's posture and its angles."""

from __future__ import annotations

import numpy as np

from quadgait.posture import quaternion, yaw_roll_pitch


def test_quaternion_inverts_yaw_roll_pitch():
    rng = np.random.default_rng(3)
    yaw, pitch, roll = rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)
    found = yaw_roll_pitch(quaternion(yaw, pitch, roll))
    np.testing.assert_allclose(np.stack(found), np.stack((yaw, roll, pitch)), atol=1e-12)
