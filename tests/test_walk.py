"""Composite walking and step limits (paper §6, Figs. 6–7)."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import gait, kinematics, robots, walk

ERS210 = robots.load("ers210")
TROT = gait.preset("trot")


@pytest.fixture(scope="module")
def trot() -> walk.GaitArrays:
    return walk.GaitArrays.of(ERS210, [TROT])


@pytest.fixture(scope="module")
def limits(trot) -> walk.StepLimits:
    return walk.step_limits(ERS210, trot)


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


def test_the_papers_signs_map_to_rep_103():
    command = walk.Command.from_paper(forward=0.2, right=0.1, turn_right=0.5)
    assert (command.vx, command.vy, command.wz) == (0.2, -0.1, -0.5)


@pytest.mark.parametrize(
    ("fields", "message"),
    [({"vx": float("nan")}, "vx"), ({"wz": 1e9}, "wz"), ({"vy": "fast"}, "vy must be a number")],
)
def test_bad_commands_are_rejected_naming_the_field(fields, message):
    with pytest.raises(walk.CommandError, match=message):
        walk.Command(**fields)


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
    vectors = walk.stroke_vectors(command, trot.centres, trot.stance_time)
    scale = limits.scale(vectors)
    assert 0 < scale[0] < 1
    scaled = vectors * scale[:, None, None]
    assert np.all(np.linalg.norm(scaled, axis=-1) <= limits.along(scaled) + 1e-9)
    # The binding leg sits exactly on its limit.
    assert np.isclose(np.max(np.linalg.norm(scaled, axis=-1) / limits.along(scaled)), 1.0)


def test_a_small_command_is_not_scaled(trot, limits):
    vectors = walk.stroke_vectors([[0.02, 0.0, 0.0]], trot.centres, trot.stance_time)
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
    slow_limits = walk.step_limits(ERS210, trot)
    fast_limits = walk.step_limits(fast, trot)
    assert np.all(fast_limits.length >= slow_limits.length - 1e-4)
    assert fast_limits.length.mean() > slow_limits.length.mean()


def test_an_impossible_posture_has_zero_step_limits():
    crouch = TROT.replace(front_foot=(0.12, 0.0))  # paw far ahead of the shoulder
    arrays = walk.GaitArrays.of(ERS210, [crouch])
    limits = walk.step_limits(ERS210, arrays)
    assert np.all(limits.length[0, :2] == 0.0)


@pytest.mark.parametrize("direction", ["forward", "backward", "sideways", "turn"])
def test_largest_command_sits_exactly_on_the_step_limits(trot, limits, direction):
    command = walk.largest_command(trot, limits, direction)
    vectors = walk.stroke_vectors(command, trot.centres, trot.stance_time)
    assert limits.scale(vectors)[0] == pytest.approx(1.0)
    assert limits.scale(vectors * 1.05)[0] < 1.0
    unit = np.array(walk.DIRECTIONS[direction])
    assert np.allclose(command[0] / np.abs(command[0]).max(), unit)


def test_stance_speed_limit_is_where_the_first_joint_reaches_its_speed_limit(trot):
    speed = walk.stance_speed_limit(ERS210, trot, "forward")[0]
    legs = kinematics.LegSet.of(list(ERS210.legs.values()))
    centres = trot.posture.neutral[0]
    angles = kinematics.inverse(legs, trot.posture.leg_frame(trot.posture.neutral)[0])
    # Paw moving backward at `speed` in stance: finite-difference the joints along that line.
    step = 1e-5
    behind = centres - np.array([step, 0.0, 0.0])
    later = kinematics.inverse(legs, trot.posture.leg_frame(behind[None])[0])
    rates = np.abs(later - angles) / (step / speed)
    assert np.max(rates / legs.max_speed) == pytest.approx(1.0, rel=1e-3)


def test_unknown_direction_names_the_choices(trot, limits):
    with pytest.raises(ValueError, match="choose from forward"):
        walk.largest_command(trot, limits, "upward")


def test_quaternion_inverts_yaw_roll_pitch():
    from quadgait.posture import quaternion, yaw_roll_pitch

    rng = np.random.default_rng(3)
    yaw, pitch, roll = rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)
    found = yaw_roll_pitch(quaternion(yaw, pitch, roll))
    np.testing.assert_allclose(np.stack(found), np.stack((yaw, roll, pitch)), atol=1e-12)
