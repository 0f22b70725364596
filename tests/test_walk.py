"""Composite walking: a walk command's stroke vectors (paper §6, Fig. 6)."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import gait, robots, walk
from quadgait.gait_arrays import GaitArrays

ERS210 = robots.load("ers210")
TROT = gait.preset("trot")


@pytest.fixture(scope="module")
def trot() -> GaitArrays:
    return GaitArrays.of(ERS210, [TROT])


def test_forward_command_gives_every_leg_the_same_forward_stroke(trot):
    vectors = walk.stroke_vectors([[0.2, 0.0, 0.0]], trot.centres, trot.stance_time)
    expected = 0.2 * TROT.power_ratio * TROT.period
    np.testing.assert_allclose(vectors[0], [[expected, 0.0]] * 4)


def test_turning_part_is_tangent_to_the_circle_through_each_foot(trot):
    parts = walk.stroke_parts([[0.0, 0.0, 1.0]], trot.centres, trot.stance_time)
    turning = parts[0, 2]  # (4, 2)
    centres = trot.centres[0]
    assert np.allclose(np.sum(turning * centres, axis=-1), 0.0)  # perpendicular to the radius
    # Counter-clockwise: the front-left foot moves left-and-back... rather, back and to the left
    # of the body it moves toward −x; the front-right toward +x.
    assert turning[0, 0] < 0 < turning[1, 0]
    np.testing.assert_allclose(
        np.linalg.norm(turning, axis=-1),
        np.linalg.norm(centres, axis=-1) * TROT.power_ratio * TROT.period,
    )


def test_stroke_vector_is_the_sum_of_forward_sideways_and_turning_parts(trot):
    command = np.array([[0.15, -0.05, 0.7]])
    parts = walk.stroke_parts(command, trot.centres, trot.stance_time)
    total = walk.stroke_vectors(command, trot.centres, trot.stance_time)
    np.testing.assert_allclose(parts.sum(axis=1), total)


def test_body_velocity_inverts_the_stroke_vectors(trot):
    command = np.array([[0.12, 0.04, -0.9]])
    vectors = walk.stroke_vectors(command, trot.centres, trot.stance_time)
    np.testing.assert_allclose(walk.body_velocity(vectors, trot.centres, trot.stance_time), command)
