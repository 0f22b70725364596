"""Step limits: how long each leg's stroke may be, and why a leg cannot step (paper Fig. 7)."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import gait, kinematics, robots
from quadgait.command import DIRECTIONS
from quadgait.feasibility import StepLimits, largest_command, step_limits
from quadgait.gait_arrays import GaitArrays
from quadgait.walk import stroke_vectors

ERS210 = robots.load("ers210")
TROT = gait.preset("trot")


@pytest.fixture(scope="module")
def trot() -> GaitArrays:
    return GaitArrays.of(ERS210, [TROT])


@pytest.fixture(scope="module")
def limits(trot) -> StepLimits:
    return step_limits(ERS210, trot)


def test_step_limits_are_positive_and_finite_in_every_direction(limits):
    assert limits.length.shape == (1, 4, 36)
    assert np.all(limits.length > 0.005)
    assert np.all(limits.length < 0.3)


def test_strokes_just_inside_the_limit_respect_reach_range_and_speed(trot, limits):
    """Check the limit with an independent dense sampling of the whole stroke."""
    legs = kinematics.LegSet.of(list(ERS210.legs.values()))
    samples = 400
    clock = np.arange(samples) / samples
    phases = (clock[:, None] + trot.offsets[0]) % 1.0  # (S, 4)
    for k in range(0, 36, 6):
        direction = limits.directions[k]
        for fraction, should_pass in ((0.97, True), (1.15, False)):
            length = limits.length[0, :, k] * fraction  # (4,)
            unit = np.array([np.cos(direction), np.sin(direction)])
            vectors = (length[:, None] * unit)[None, None].repeat(samples, axis=1)  # (1,S,4,2)
            paws = trot.paw_positions(phases[None], *trot.stroke_ends(vectors))
            angles, reachable = kinematics.solve(legs, trot.posture.leg_frame(paws))
            inside = kinematics.within_limits(legs, angles)
            dt = TROT.period / samples
            speed = np.abs(np.diff(angles, axis=1, append=angles[:, :1])) / dt
            fast = np.any(speed > legs.max_speed * 1.03, axis=-1)
            ok = np.all(reachable & inside & ~fast, axis=1)[0]  # (4,)
            if should_pass:
                assert ok.all(), (direction, fraction, ok)
            else:
                assert not ok.all(), (direction, fraction)


def test_a_command_beyond_the_limits_is_scaled_down_keeping_its_direction(trot, limits):
    command = np.array([[2.0, 0.5, 1.0]])
    vectors = stroke_vectors(command, trot.centres, trot.stance_time)
    scale = limits.scale(vectors)
    assert 0 < scale[0] < 1
    scaled = vectors * scale[:, None, None]
    assert np.all(np.linalg.norm(scaled, axis=-1) <= limits.along(scaled) + 1e-9)
    # The binding leg sits exactly on its limit.
    assert np.isclose(np.max(np.linalg.norm(scaled, axis=-1) / limits.along(scaled)), 1.0)


def test_a_small_command_is_not_scaled(trot, limits):
    vectors = stroke_vectors([[0.02, 0.0, 0.0]], trot.centres, trot.stance_time)
    assert limits.scale(vectors)[0] == 1.0


def test_faster_joints_allow_longer_steps(trot):
    fast = ERS210.model_copy(
        update={
            "legs": {
                name: leg.model_copy(
                    update={
                        "joints": tuple(
                            joint.model_copy(update={"max_speed": joint.max_speed * 3})
                            for joint in leg.joints
                        )
                    }
                )
                for name, leg in ERS210.legs.items()
            }
        }
    )
    slow_limits = step_limits(ERS210, trot)
    fast_limits = step_limits(fast, trot)
    assert np.all(fast_limits.length >= slow_limits.length - 1e-4)
    assert fast_limits.length.mean() > slow_limits.length.mean()


def test_an_impossible_posture_has_zero_step_limits():
    crouch = TROT.replace(front_foot=(0.12, 0.0))  # paw far ahead of the shoulder
    arrays = GaitArrays.of(ERS210, [crouch])
    limits = step_limits(ERS210, arrays)
    assert np.all(limits.length[0, :2] == 0.0)


@pytest.mark.parametrize("direction", ["forward", "backward", "sideways", "turn"])
def test_largest_command_sits_exactly_on_the_step_limits(trot, limits, direction):
    command = largest_command(trot, limits, direction)
    vectors = stroke_vectors(command, trot.centres, trot.stance_time)
    assert limits.scale(vectors)[0] == pytest.approx(1.0)
    assert limits.scale(vectors * 1.05)[0] < 1.0
    unit = np.array(DIRECTIONS[direction])
    assert np.allclose(command[0] / np.abs(command[0]).max(), unit)


def test_unknown_direction_names_the_choices(trot, limits):
    with pytest.raises(ValueError, match="choose from forward"):
        largest_command(trot, limits, "upward")
