"""The motion engine: one frame from command to twelve joint targets."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadgait import gait, kinematics, robots
from quadgait.command import Command, CommandError
from quadgait.engine import BatchEngine, Engine
from quadgait.feasibility import step_limits
from quadgait.gait_arrays import GaitArrays
from quadgait.walk import stroke_vectors

ERS210 = robots.load("ers210")
GO1 = robots.load("go1")
TROT = gait.preset("trot")


def run(engine: Engine, command, frames: int) -> np.ndarray:
    return np.array([engine.step(command) for _ in range(frames)])


def test_step_returns_twelve_targets_named_as_in_the_robot_file():
    engine = Engine(ERS210, TROT)
    targets = engine.step(Command(0.1))
    assert targets.shape == (12,)
    assert engine.joint_names == ERS210.joint_names
    assert engine.joint_names[2] == "fl_knee"
    assert engine.frame == 0.008


def test_targets_put_the_paws_where_the_stroke_says():
    engine = Engine(ERS210, TROT)
    run(engine, Command(0.05), 200)  # long enough for the rate limit to have caught up
    legs = kinematics.LegSet.of(list(ERS210.legs.values()))
    paws_leg = kinematics.forward(legs, engine.targets.reshape(4, 3))
    posture = engine._batch.gaits.posture
    expected = posture.leg_frame(engine.paws[None])[0]
    np.testing.assert_allclose(paws_leg, expected, atol=2e-3)


def test_stance_paws_move_backward_at_the_commanded_speed():
    engine = Engine(ERS210, TROT)
    speed = 0.1
    run(engine, Command(speed), 100)
    previous_paws, previous_stance = engine.paws.copy(), engine.stance.copy()
    engine.step()
    both = previous_stance & engine.stance
    assert both.any()
    velocity = (engine.paws - previous_paws) / engine.frame
    np.testing.assert_allclose(velocity[both, 0], -speed, atol=1e-9)
    np.testing.assert_allclose(velocity[both, 1:], 0.0, atol=1e-9)


def test_no_target_moves_faster_than_its_joint_allows_even_when_everything_changes():
    engine = Engine(ERS210, TROT)
    limit = ERS210.joint_array("max_speed").reshape(12) * engine.frame
    history = [engine.targets.copy()]
    commands = [Command(0.2), Command(-0.2, 0.1, 1.5), Command(0.0, 0.0, -2.0), Command()]
    for index in range(400):
        if index == 120:
            engine.set_gait(gait.preset("pace").replace(power_ratio=0.45, period=0.5))
        if index == 260:
            engine.set_gait(gait.preset("walk"))
        history.append(engine.step(commands[(index // 50) % 4]).copy())
    moves = np.abs(np.diff(np.array(history), axis=0))
    assert np.all(moves <= limit + 1e-12)


def test_targets_stay_inside_the_joint_ranges():
    engine = Engine(ERS210, TROT)
    targets = run(engine, Command(5.0, 3.0, 10.0), 300)
    lower = ERS210.joint_array("lower").reshape(12)
    upper = ERS210.joint_array("upper").reshape(12)
    assert np.all(targets >= lower) and np.all(targets <= upper)
    assert np.isfinite(targets).all()


def test_a_command_beyond_the_step_limits_is_scaled_and_reported():
    engine = Engine(ERS210, TROT)
    engine.step(Command(3.0))
    assert engine.clipped
    assert 0 < engine.scale < 1
    np.testing.assert_allclose(engine.command, [3.0 * engine.scale, 0.0, 0.0])
    engine.step(Command(0.01))
    assert not engine.clipped and engine.scale == 1.0


def test_changing_the_period_keeps_the_clock_continuous():
    engine = Engine(ERS210, TROT)
    run(engine, Command(0.1), 30)
    before = engine.clock
    engine.set_gait(TROT.replace(period=0.8))
    engine.step()
    assert np.isclose(engine.clock, before + engine.frame / 0.8)


def test_an_invalid_gait_change_keeps_the_old_gait():
    engine = Engine(ERS210, TROT)
    with pytest.raises(gait.GaitError, match="front_height"):
        engine.set_gait(TROT.replace(front_height=0.3))
    with pytest.raises(gait.GaitError, match="cannot step in place"):
        engine.set_gait(TROT.replace(front_foot=(0.12, 0.0)))
    assert engine.gait == TROT
    assert np.isfinite(engine.step(Command(0.1))).all()


def test_bad_commands_raise_and_leave_the_command_unchanged():
    engine = Engine(ERS210, TROT)
    engine.step(Command(0.1))
    with pytest.raises(CommandError, match="vx"):
        engine.step([np.nan, 0.0, 0.0])
    np.testing.assert_allclose(engine.command, [0.1, 0.0, 0.0])


def test_batch_engine_equals_single_engines():
    gaits = [TROT, gait.preset("walk"), gait.preset("pace").replace(stroke="bezier")]
    commands = np.array([[0.1, 0.0, 0.0], [0.0, 0.05, 0.3], [-0.08, 0.0, -0.5]])
    batch = BatchEngine(ERS210, gaits)
    singles = [Engine(ERS210, g) for g in gaits]
    for _ in range(120):
        together = batch.step(commands)
        apart = np.array([e.step(c) for e, c in zip(singles, commands, strict=True)])
        np.testing.assert_allclose(together, apart, atol=1e-12)


def test_the_go1_walks_with_its_own_trot():
    go1_trot = TROT.replace(
        name="go1-trot",
        front_height=0.30,
        back_height=0.30,
        front_foot=(0.0, 0.0),
        back_foot=(0.0, 0.0),
        front_lift=0.06,
        back_lift=0.06,
        period=0.4,
    )
    engine = Engine(GO1, go1_trot)
    targets = run(engine, Command(0.5), 200)
    assert np.isfinite(targets).all()
    assert not engine.clipped
    assert targets[:, 2].max() < 0  # the Go1's knees bend the negative way


@settings(max_examples=40, deadline=None)
@given(
    beta=st.floats(0.0, 1.0),
    alpha=st.floats(0.0, 1.0),
    phi=st.floats(0.0, 1.0),
    period=st.floats(0.3, 4.0),
    lift=st.floats(0.0, 0.01),
    shape=st.sampled_from(["rectangle", "hermite", "half_ellipse", "bezier"]),
    command=st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-50, 50)),
)
def test_any_valid_gait_and_command_gives_finite_limited_targets(
    beta, alpha, phi, period, lift, shape, command
):
    candidate = TROT.replace(
        power_ratio=beta,
        left_right_phase=alpha,
        diagonal_phase=phi,
        period=period,
        front_lift=lift,
        back_lift=lift,
        stroke=shape,
    )
    try:
        engine = Engine(ERS210, candidate)
    except gait.GaitError:
        return  # rejected with a reason: cannot step in place within the servo limits
    limit = ERS210.joint_array("max_speed").reshape(12) * engine.frame
    lower = ERS210.joint_array("lower").reshape(12)
    upper = ERS210.joint_array("upper").reshape(12)
    previous = engine.targets.copy()
    for _ in range(60):
        targets = engine.step(command)
        assert np.isfinite(targets).all()
        assert np.all(np.abs(targets - previous) <= limit + 1e-12)
        assert np.all((targets >= lower) & (targets <= upper))
        previous = targets.copy()


def test_a_lead_commands_each_paw_where_its_stroke_will_be_that_much_later():
    """front_lead / back_lead make up for servo lag: the targets run ahead of the clock, the
    stance and swing flags do not."""
    frames_ahead = 3
    lead = frames_ahead * ERS210.motion_frame
    led = Engine(ERS210, TROT.replace(front_lead=lead, back_lead=0.0))
    plain = Engine(ERS210, TROT)
    command = Command(0.05)
    led_targets = run(led, command, 300)
    plain_targets = run(plain, command, 300 + frames_ahead)
    # Front legs (targets 0-5) are the plain engine's three frames later; rear ones are not led.
    np.testing.assert_allclose(led_targets[-1, :6], plain_targets[-1, :6], atol=1e-9)
    np.testing.assert_allclose(led_targets[-1, 6:], plain_targets[-1 - frames_ahead, 6:], atol=1e-9)
    # The gait clock, and so the stance flags, are the same with and without the lead.
    check = Engine(ERS210, TROT)
    run(check, command, 300)
    np.testing.assert_array_equal(led.stance, check.stance)
    assert led.clock == pytest.approx(check.clock)


def test_reach_limited_gaits_step_further_and_step_fraction_scales_the_limit():
    trot = TROT  # step_limit: joint_speed, the default
    variants = [
        trot,
        trot.replace(step_limit="reach"),
        trot.replace(step_limit="reach", step_fraction=0.5),
    ]
    arrays = GaitArrays.of(ERS210, variants)
    limits = step_limits(ERS210, arrays).length  # (3, 4, K)
    assert np.all(limits[1] >= limits[0] - 1e-9) and limits[1].mean() > 1.5 * limits[0].mean()
    np.testing.assert_allclose(limits[2], 0.5 * limits[1], rtol=1e-12)


def test_a_nan_in_the_raw_angles_never_reaches_a_servo(monkeypatch):
    engine = Engine(ERS210, TROT)
    run(engine, Command(0.1), 20)
    previous = engine.targets.copy()
    batch = engine._batch
    computed = batch._frame_targets

    def broken() -> np.ndarray:
        raw = computed().copy()
        raw[0, [0, 4, 11]] = np.nan
        raw[0, 7] = np.inf
        return raw

    monkeypatch.setattr(batch, "_frame_targets", broken)
    targets = engine.step()
    assert np.isfinite(targets).all()
    window = batch._speed_step[0]  # each joint's max_speed × frame
    assert np.all(np.abs(targets - previous) <= window + 1e-12)
    lower, upper = batch._lower[0], batch._upper[0]
    assert np.all((targets >= lower) & (targets <= upper))


def test_a_new_command_every_frame_is_scaled_as_the_step_limits_say():
    engine = Engine(ERS210, TROT)
    limits, arrays = engine.step_limits, engine._batch.gaits
    rng = np.random.default_rng(5)
    for values in rng.uniform([-0.4, -0.3, -2.5], [0.4, 0.3, 2.5], (200, 3)):
        engine.step(Command(*values))
        vectors = stroke_vectors(values[None], arrays.centres, arrays.stance_time)
        assert 0 < engine.scale <= limits.scale(vectors)[0] + 1e-12
        np.testing.assert_allclose(engine.command, values * engine.scale, rtol=1e-12)
        assert engine.clipped == (engine.scale < 1.0)


def test_a_command_array_changed_in_place_takes_effect_at_the_next_frame():
    batch = BatchEngine(ERS210, [TROT, TROT])
    commands = np.zeros((2, 3))
    batch.step(commands)
    commands[1, 0] = 0.1
    batch.step(commands)
    np.testing.assert_allclose(batch.command, [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    commands[1, 0] = 0.2  # the engine keeps its own copy
    np.testing.assert_allclose(batch.command[1], [0.1, 0.0, 0.0])


def test_an_engine_given_its_step_limits_does_not_compute_them(monkeypatch):
    limits = step_limits(ERS210, GaitArrays.of(ERS210, [TROT]))

    def computed(*arguments, **keywords):
        raise AssertionError("step limits computed again")

    monkeypatch.setattr("quadgait.engine.step_limits", computed)
    engine = Engine(ERS210, TROT, limits=limits)
    assert engine.step_limits is limits
    assert np.isfinite(engine.step(Command(0.1))).all()


def test_at_a_zero_command_the_legs_come_to_rest_with_every_paw_down():
    engine = Engine(ERS210, TROT)
    run(engine, Command(0.1), 200)
    assert engine.resting == 0.0 and not engine.stance.all()  # walking: two paws swing
    frames = round(0.5 * TROT.period / engine.frame) + 1  # the lift fades over half a period
    run(engine, Command(), frames)
    assert engine.resting == 1.0 and engine.stance.all()
    still = run(engine, Command(), 100)
    np.testing.assert_allclose(still, still[:1].repeat(100, axis=0), atol=1e-12)
    # At rest the paws stand on the floor at their stroke centres.
    legs = kinematics.LegSet.of(list(ERS210.legs.values()))
    posture = engine._batch.gaits.posture
    paws = kinematics.forward(legs, engine.targets.reshape(4, 3))
    np.testing.assert_allclose(paws, posture.leg_frame(posture.neutral)[0], atol=1e-9)


def test_a_command_after_rest_lifts_the_swing_paws_at_the_next_frame():
    engine = Engine(ERS210, TROT)
    standing = run(engine, Command(), 100)[-1]  # the command is zero from the start
    assert engine.resting == 1.0
    moved = engine.step(Command(0.1))
    assert engine.resting == 0.0 and not engine.stance.all()
    assert not np.allclose(moved, standing)
    batch = BatchEngine(ERS210, [TROT, TROT])
    for _ in range(100):
        batch.step(np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_array_equal(batch.resting, [0.0, 1.0])
