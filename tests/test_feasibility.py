"""Step limits: how long each leg's stroke may be, and why a leg cannot step (paper Fig. 7)."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import gait, kinematics, robots
from quadgait.command import DIRECTIONS
from quadgait.feasibility import ScaleTable, StepLimits, largest_command, step_limits
from quadgait.gait_arrays import GaitArrays
from quadgait.walk import stroke_map, stroke_vectors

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
    table = ScaleTable.of(limits)
    vectors = (command[:, None] @ stroke_map(trot.centres, trot.stance_time))[:, 0]
    assert table.scale(vectors)[0] == pytest.approx(1.0)
    assert table.scale(vectors * 1.001)[0] < 1.0
    # Never beyond what the limits interpolated in angle allow.
    exact = stroke_vectors(command, trot.centres, trot.stance_time)
    assert limits.scale(exact)[0] == pytest.approx(1.0)
    unit = np.array(DIRECTIONS[direction])
    assert np.allclose(command[0] / np.abs(command[0]).max(), unit)


def test_unknown_direction_names_the_choices(trot, limits):
    with pytest.raises(ValueError, match="choose from forward"):
        largest_command(trot, limits, "upward")


def _table_and_exact(limits: StepLimits, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scales of stroke vectors (M, 4, 2) for one gait's limits: the table's, the exact one."""
    count = len(vectors)
    many = StepLimits(limits.directions, np.broadcast_to(limits.length, (count, 4, 36)))
    table = ScaleTable.of(many)
    flat = np.concatenate((vectors[..., 0], vectors[..., 1]), axis=-1)  # x of 4 legs, then y
    return table.scale(flat), many.scale(vectors)


@pytest.mark.parametrize("name", ["trot", "ers210-fast", "ers210-trot"])
def test_the_scale_table_is_never_looser_than_the_exact_scale_and_equal_at_its_samples(name):
    chosen = gait.load(next(path for path in gait.gait_files() if path.stem == name))
    arrays = GaitArrays.of(ERS210, [chosen])
    limits = step_limits(ERS210, arrays)
    rng = np.random.default_rng(7)
    commands = rng.uniform([-0.4, -0.4, -3.0], [0.4, 0.4, 3.0], (20_000, 3))
    vectors = stroke_vectors(commands, arrays.centres, arrays.stance_time)
    table, exact = _table_and_exact(limits, vectors)
    assert np.all(table <= exact + 1e-12)
    assert np.all(table > 0)
    assert np.mean(table / exact) > 0.95  # what the straight edges give away, on average
    # Each leg at one of the sampled directions, at random lengths: equal.
    sample = rng.integers(0, 36, (2000, 4))
    angle = limits.directions[sample]
    length = rng.uniform(0.0, 0.2, (2000, 4, 1))
    at_samples = length * np.stack((np.cos(angle), np.sin(angle)), axis=-1)
    table, exact = _table_and_exact(limits, at_samples)
    np.testing.assert_allclose(table, exact, rtol=1e-9)


def test_the_scale_table_one_robot_at_a_time_equals_its_arrays(trot, limits):
    table = ScaleTable.of(limits)
    rng = np.random.default_rng(3)
    for vector in rng.normal(0.0, 0.05, (500, 1, 8)):
        assert table.scale_one(vector[0].tolist()) == pytest.approx(table.scale(vector)[0], 1e-12)
    assert table.scale_one([0.0] * 8) == 1.0


def test_a_leg_that_cannot_step_admits_no_stroke_in_the_table():
    crouch = TROT.replace(front_foot=(0.12, 0.0))
    arrays = GaitArrays.of(ERS210, [crouch])
    table = ScaleTable.of(step_limits(ERS210, arrays))
    vectors = np.array([[0.01, 0.0, 0.0]])[:, None] @ stroke_map(arrays.centres, arrays.stance_time)
    assert table.scale(vectors[:, 0])[0] < 1e-6
    assert table.scale(np.zeros((1, 8)))[0] == 1.0


def test_side_scale_lengthens_the_sideways_step_alone_up_to_the_whole_limit():
    """A body may track a longer step sideways than forward (the ERS-210's reach allows 2/3 of
    its forward command sideways): side_scale shapes the limit as an ellipse."""
    ers210 = robots.load("ers210")
    base = gait.resolve("ers210-trot", ers210).replace(step_fraction=0.3, side_scale=1.0)

    def largest(chosen):
        arrays = GaitArrays.of(ers210, [chosen])
        limits = step_limits(ers210, arrays)
        return {d: np.abs(largest_command(arrays, limits, d)[0]).max() for d in DIRECTIONS}

    plain, wider = largest(base), largest(base.replace(side_scale=2.0))
    assert wider["forward"] == pytest.approx(plain["forward"], rel=1e-9)
    assert wider["backward"] == pytest.approx(plain["backward"], rel=1e-9)
    assert wider["sideways"] == pytest.approx(2.0 * plain["sideways"], rel=0.02)
    whole = largest(base.replace(step_fraction=1.0, side_scale=1.0))
    capped = largest(base.replace(side_scale=5.0))  # 0.3 × 5 = 1.5: at most the whole limit
    assert capped["sideways"] == pytest.approx(whole["sideways"], rel=0.02)


def test_turn_scale_lengthens_the_turn_alone_and_never_past_the_legs_reach():
    """A body tracked its turning command to 2.5 rad/s where it tracked forward only 42% of the
    same share (docs/performance.md): turn_scale gives the turn its own share."""
    from quadgait.engine import BatchEngine

    base = gait.resolve("ers210-trot", ERS210).replace(step_fraction=0.2, turn_scale=1.0)

    def largest(chosen):
        arrays = GaitArrays.of(ERS210, [chosen])
        limits = step_limits(ERS210, arrays)
        return {d: largest_command(arrays, limits, d)[0] for d in DIRECTIONS}, arrays, limits

    plain, _, _ = largest(base)
    turning, _, _ = largest(base.replace(turn_scale=1.5))
    for direction in ("forward", "backward", "sideways", "left"):
        assert turning[direction] == pytest.approx(plain[direction], rel=1e-9)
    assert turning["turn"][2] == pytest.approx(1.5 * plain["turn"][2], rel=1e-6)
    # Past the whole reach it stops there: the turning strokes at most touch it.
    capped, _, _ = largest(base.replace(turn_scale=5.0))
    whole, _, _ = largest(base.replace(step_fraction=1.0))
    assert abs(capped["turn"][2]) == pytest.approx(abs(whole["turn"][2]), rel=0.02)
    assert abs(capped["turn"][2]) < 5.0 * abs(plain["turn"][2])
    # The engine scales a command as largest_command says, alone and with a step beside it,
    # and no leg's stroke leaves its reach.
    engine = BatchEngine(ERS210, [base.replace(turn_scale=1.5)])
    turning, _, limits = largest(base.replace(turn_scale=1.5))
    engine.set_commands(np.array([2.0 * turning["turn"]]))
    assert engine.command[0] == pytest.approx(turning["turn"], rel=1e-6)
    for mixed in ([0.3, 0.0, -3.0], [0.0, 0.2, 2.5], [-0.1, -0.1, 1.0], [0.0, 0.0, 9.0]):
        engine.set_commands(np.array([mixed]))
        direction = np.array(mixed) / np.linalg.norm(mixed)
        top = largest_command(engine.gaits, limits, tuple(direction))[0]
        expected = top if np.linalg.norm(top) < np.linalg.norm(mixed) else np.array(mixed)
        assert engine.command[0] == pytest.approx(expected, rel=1e-6, abs=1e-9)
        vectors = stroke_vectors(engine.command, engine.gaits.centres, engine.gaits.stance_time)
        reach = StepLimits(limits.directions, limits.reach).along(vectors)
        assert np.all(np.hypot(vectors[..., 0], vectors[..., 1]) <= reach + 1e-9)
    # Robots side by side, one turning on a larger share, one not: each as alone.
    pair = BatchEngine(ERS210, [base.replace(turn_scale=1.5), base])
    plain, _, _ = largest(base)
    pair.set_commands(np.array([2.0 * turning["turn"], 2.0 * turning["turn"]]))
    assert pair.command[0] == pytest.approx(turning["turn"], rel=1e-6)
    assert pair.command[1] == pytest.approx(plain["turn"], rel=1e-6)
