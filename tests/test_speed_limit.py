"""The physical limit of walking speed: what the servos' torque-speed curves allow at all."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadgait import gait, kinematics, robots
from quadgait.gait_arrays import GaitArrays
from quadgait.posture import Posture
from quadgait.speed_limit import physical_limit, posture_limits, stance_speed_limit

ERS210 = robots.load("ers210")


def _posture(robot, trot):
    return Posture.of(
        robot,
        np.array([trot.front_height]),
        np.array([trot.back_height]),
        np.array([trot.front_foot]),
        np.array([trot.back_foot]),
    )


def test_at_recommended_speeds_the_limit_is_the_stance_speed_limit_of_that_posture():
    trot = gait.preset("ers210-trot")
    arrays = GaitArrays.of(ERS210, [trot])
    limit = posture_limits(ERS210, _posture(ERS210, trot), (1.0, 0.0, 0.0), use_recommended=True)
    assert limit[0] == pytest.approx(stance_speed_limit(ERS210, arrays, "forward")[0])


def test_load_lowers_the_limit_below_the_no_load_speed_and_more_torque_raises_it():
    trot = gait.preset("ers210-trot")
    posture = _posture(ERS210, trot)
    loaded = posture_limits(ERS210, posture, (1.0, 0.0, 0.0))[0]
    stronger = ERS210.model_copy(
        update={
            "legs": {
                name: leg.model_copy(
                    update={
                        "joints": [
                            j.model_copy(update={"max_torque": 10 * j.max_torque})
                            for j in leg.joints
                        ]
                    }
                )
                for name, leg in ERS210.legs.items()
            }
        }
    )
    unloaded = posture_limits(stronger, posture, (1.0, 0.0, 0.0))[0]
    assert 0 < loaded < unloaded


def test_no_posture_in_the_robots_range_beats_the_best_one_found():
    best = physical_limit(ERS210, "forward", samples=5)
    assert 0.2 < best.speed < 1.5  # m/s: the ERS-210's legs and its 6 rad/s servos
    low, high = ERS210.gait_limits.height
    assert low <= best.front_height <= high and low <= best.back_height <= high
    # Random postures in the same ranges do no better.
    rng = np.random.default_rng(0)
    count = 500
    posture = Posture.of(
        ERS210,
        rng.uniform(low, high, count),
        rng.uniform(low, high, count),
        rng.uniform([-0.05, -0.007], [0.05, 0.05], (count, 2)),
        rng.uniform([-0.05, -0.007], [0.05, 0.05], (count, 2)),
    )
    assert posture_limits(ERS210, posture, (1.0, 0.0, 0.0)).max() <= best.speed * 1.05


def test_an_unreachable_posture_has_no_speed():
    posture = Posture.of(
        ERS210, np.array([0.3]), np.array([0.3]), np.zeros((1, 2)), np.zeros((1, 2))
    )
    assert posture_limits(ERS210, posture, (1.0, 0.0, 0.0))[0] == 0.0


def test_unknown_direction_is_refused():
    with pytest.raises(KeyError):
        physical_limit(ERS210, "upward")


def test_the_bound_at_the_recommended_speeds_comes_with_it():
    best = physical_limit(ERS210, "forward", samples=5)
    assert dataclasses.is_dataclass(best)
    assert 0 < best.recommended_speed < 1.0


@pytest.fixture(scope="module")
def trot() -> GaitArrays:
    return GaitArrays.of(ERS210, [gait.preset("trot")])


def test_stance_speed_limit_is_where_the_first_joint_reaches_its_speed_limit(trot):
    speed = stance_speed_limit(ERS210, trot, "forward")[0]
    legs = kinematics.LegSet.of(list(ERS210.legs.values()))
    centres = trot.posture.neutral[0]
    angles = kinematics.inverse(legs, trot.posture.leg_frame(trot.posture.neutral)[0])
    # Paw moving backward at `speed` in stance: finite-difference the joints along that line.
    step = 1e-5
    behind = centres - np.array([step, 0.0, 0.0])
    later = kinematics.inverse(legs, trot.posture.leg_frame(behind[None])[0])
    rates = np.abs(later - angles) / (step / speed)
    assert np.max(rates / legs.max_speed) == pytest.approx(1.0, rel=1e-3)
