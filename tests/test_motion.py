"""Fixed motions (quadgait.motion): files, validation, interpolation, the servo limits, the
hand-back to walking, and short simulated checks that the shipped motions do what they say."""

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import motion, robots
from quadgait.cli.motion import simulate
from quadgait.motion import Interpolation, MotionError, MotionPlayer, Trajectory
from quadgait.posture import quaternion, yaw_roll_pitch

ROBOT = robots.load("ers210")
GO1 = robots.load("go1")
PUPPER = robots.load("pupper")
GAIT = gait_module.resolve(ROBOT.default_gait, ROBOT)
STANDING = motion.standing_pose(ROBOT, GAIT)
LIMIT = ROBOT.joint_array("max_speed").ravel()
LOWER, UPPER = ROBOT.joint_array("lower").ravel(), ROBOT.joint_array("upper").ravel()


def joints(values) -> dict[str, float]:
    return dict(zip(ROBOT.joint_names, np.asarray(values, dtype=float).tolist(), strict=True))


def a_motion(*poses, interpolation="minimum_jerk") -> dict:
    return {"robot": "ers210", "interpolation": interpolation, "poses": list(poses)}


# -- files and validation ----------------------------------------------------------------------


def test_every_shipped_motion_loads_for_its_robot():
    names = motion.shipped("ers210")
    assert set(names) == {
        "stand", "sit", "lie", "get-up-from-side", "get-up-from-back", "get-up-from-front",
        "kick-forward", "wave",
    }  # fmt: skip
    for name in names:
        loaded = motion.resolve(name, ROBOT)
        assert loaded.name == name
        assert motion.key_angles(loaded, ROBOT).shape == (len(loaded.poses), 12)
    assert set(motion.shipped("go1")) == {"stand", "sit", "lie"}
    for name in motion.shipped("go1"):
        assert motion.key_angles(motion.resolve(name, GO1), GO1).shape[1] == 12
    assert set(motion.shipped("pupper")) == {"stand", "lie"}
    for name in motion.shipped("pupper"):
        assert motion.key_angles(motion.resolve(name, PUPPER), PUPPER).shape[1] == 12


def test_a_joint_outside_its_range_is_named_with_its_key_pose_and_range():
    bad = STANDING.copy()
    bad[2] = 3.0  # fl_knee: its range ends at 2.5656 rad
    data = a_motion({"time": 0.5, "joints": joints(STANDING)}, {"time": 1.0, "joints": joints(bad)})
    with pytest.raises(MotionError) as caught:
        motion.parse(data, ROBOT)
    assert caught.value.field == "poses.1.joints.fl_knee"
    assert caught.value.pose == 1
    message = str(caught.value)
    assert "key pose 1 (t = 1 s)" in message and "-0.4712 to 2.5656 rad" in message


def test_an_unreachable_paw_is_named():
    paws = motion.paw_in_body_frame(ROBOT, STANDING)
    paws[3, 2] = -0.5  # rr half a metre below the body
    data = a_motion({"time": 1.0, "paws": dict(zip(ROBOT.legs, paws.tolist(), strict=True))})
    with pytest.raises(MotionError, match="out of reach") as caught:
        motion.parse(data, ROBOT)
    assert caught.value.field == "poses.0.paws.rr"


def test_times_must_strictly_increase():
    data = a_motion(
        {"time": 1.0, "joints": joints(STANDING)}, {"time": 1.0, "joints": joints(STANDING)}
    )
    with pytest.raises(MotionError, match="strictly increase") as caught:
        motion.parse(data, ROBOT)
    assert caught.value.field == "poses.1.time"


@pytest.mark.parametrize(
    ("pose", "field"),
    [
        ({"time": -1.0, "joints": {}}, "poses.0.time"),
        ({"time": float("nan"), "joints": {}}, "poses.0.time"),
        ({"time": 1.0}, "poses.0"),  # neither joints nor paws
        ({"time": 1.0, "paws": {"fl": [0, 0, -0.1]}}, "poses.0.paws"),  # not all four legs
    ],
)
def test_malformed_key_poses_name_the_field(pose, field):
    with pytest.raises(MotionError) as caught:
        motion.parse(a_motion(pose), ROBOT)
    assert caught.value.field == field
    assert field in str(caught.value)


def test_a_missing_or_unknown_joint_and_another_robot_are_refused():
    partial = joints(STANDING)
    del partial["rr_knee"]
    with pytest.raises(MotionError, match="missing rr_knee") as caught:
        motion.parse(a_motion({"time": 1.0, "joints": partial}), ROBOT)
    assert caught.value.field == "poses.0.joints.rr_knee"
    extra = {**joints(STANDING), "fl_hip": 0.0}
    with pytest.raises(MotionError, match="no joint 'fl_hip'"):
        motion.parse(a_motion({"time": 1.0, "joints": extra}), ROBOT)
    with pytest.raises(MotionError, match="for ers210, not go1") as caught:
        motion.parse(a_motion({"time": 1.0, "joints": joints(STANDING)}), robots.load("go1"))
    assert caught.value.field == "robot"


def test_an_unknown_interpolation_and_an_unknown_name_are_refused():
    data = a_motion({"time": 1.0, "joints": joints(STANDING)}, interpolation="spline")
    with pytest.raises(MotionError, match="allowed: linear, cubic, minimum_jerk") as caught:
        motion.parse(data, ROBOT)
    assert caught.value.field == "interpolation"
    with pytest.raises(MotionError, match=r"shipped motions are .*sit"):
        motion.resolve("backflip", ROBOT)


def test_a_motion_survives_saving_and_loading(tmp_path):
    original = motion.resolve("kick-forward", ROBOT)
    motion.save(original, tmp_path / "kick.yaml")
    assert motion.load(tmp_path / "kick.yaml", ROBOT) == original


# -- interpolation -------------------------------------------------------------------------------


def test_minimum_jerk_starts_and_ends_at_rest_with_zero_acceleration():
    s = np.array([0.0, 1.0])
    assert motion.minimum_jerk(s).tolist() == [0.0, 1.0]
    assert np.allclose(motion.minimum_jerk_rate(s), 0.0)
    step = 1e-5  # the acceleration, by central differences of the rate
    acceleration = (motion.minimum_jerk_rate(s + step) - motion.minimum_jerk_rate(s - step)) / (
        2 * step
    )
    assert np.allclose(acceleration, 0.0, atol=1e-3)
    assert motion.minimum_jerk_rate(0.5) == pytest.approx(15 / 8)


def test_minimum_jerk_stops_at_every_key_pose():
    trajectory = Trajectory.through(
        np.array([0.0, 0.4, 1.0]), np.array([[0.0], [1.0], [0.2]]), Interpolation.MINIMUM_JERK
    )
    assert np.allclose(trajectory.speed(np.array([0.0, 0.4 - 1e-9, 0.4, 1.0 - 1e-9])), 0.0)
    assert trajectory.at(0.4)[0] == pytest.approx(1.0)


def test_cubic_is_continuous_in_speed_through_the_key_poses_and_never_overshoots():
    times = np.array([0.0, 0.3, 0.5, 1.2, 1.5])
    angles = np.array([[0.0], [0.5], [0.9], [1.0], [-0.4]])
    trajectory = Trajectory.through(times, angles, Interpolation.CUBIC)
    for knot in times[1:-1]:
        before, after = trajectory.speed(knot - 1e-7)[0], trajectory.speed(knot + 1e-7)[0]
        assert before == pytest.approx(after, abs=1e-4)
        assert trajectory.at(knot)[0] == pytest.approx(angles[times == knot][0, 0])
    assert trajectory.speed(0.3)[0] > 0.5  # moving through a key pose, not stopping at it
    assert trajectory.speed(1.2)[0] == 0.0  # a peak is passed at rest: no overshoot
    path = trajectory.at(np.linspace(0, 1.5, 3001))[:, 0]
    assert path.max() <= 1.0 + 1e-12 and path.min() >= -0.4 - 1e-12


def test_linear_moves_at_constant_speed_between_key_poses():
    trajectory = Trajectory.through(
        np.array([0.0, 1.0]), np.array([[0.0, 1.0], [2.0, 0.0]]), Interpolation.LINEAR
    )
    assert np.allclose(trajectory.at(np.array([0.25, 0.5])), [[0.5, 0.75], [1.0, 0.5]])
    assert np.allclose(trajectory.speed(np.array([0.1, 0.9])), [[2.0, -1.0], [2.0, -1.0]])


# -- through the servo limits --------------------------------------------------------------------


def test_a_motion_too_fast_for_a_joint_is_played_slower_and_says_which():
    far = STANDING.copy()
    far[2] += 1.2  # fl_knee 1.2 rad in 0.2 s: 9 rad/s at the minimum jerk's peak
    data = a_motion({"time": 0.5, "joints": joints(STANDING)}, {"time": 0.7, "joints": joints(far)})
    player = MotionPlayer(ROBOT, motion.parse(data, ROBOT), STANDING)
    (stretch,) = player.plan.stretches
    assert stretch.pose == 1 and stretch.joint == "fl_knee"
    assert stretch.needed == pytest.approx(15 / 8 * 1.2 / 0.2, rel=1e-3)
    assert stretch.factor == pytest.approx(stretch.needed / stretch.limit, rel=0.01)
    assert "fl_knee" in stretch.describe() and "slower" in stretch.describe()
    assert player.duration > 0.7
    peaks = player.plan.trajectory.peak_speeds()
    assert np.all(peaks <= LIMIT * (1 + 1e-6))


@pytest.mark.parametrize("kind", list(Interpolation))
def test_targets_never_pass_a_range_or_a_speed_limit_and_are_never_nan(kind):
    rng = np.random.default_rng(3)
    keys = rng.uniform(LOWER, UPPER, size=(5, 12))
    poses = [{"time": 0.1 * (i + 1), "joints": joints(key)} for i, key in enumerate(keys)]
    start = rng.uniform(LOWER - 1.0, UPPER + 1.0)  # even from outside the ranges
    start[4] = np.nan
    player = MotionPlayer(ROBOT, motion.parse(a_motion(*poses, interpolation=kind), ROBOT), start)
    assert player.plan.stretches  # 0.1 s between random poses is far too fast
    previous = player.targets.copy()
    assert np.all(np.isfinite(previous)) and np.all((previous >= LOWER) & (previous <= UPPER))
    while not player.done:
        targets = player.step().copy()
        assert np.all(np.isfinite(targets))
        assert np.all((targets >= LOWER) & (targets <= UPPER))
        assert np.all(np.abs(targets - previous) <= LIMIT * player.frame + 1e-12)
        previous = targets
        assert player.frame_index < 10_000
    assert np.allclose(previous, keys[-1])


def test_a_motion_blends_in_from_wherever_the_joints_are():
    rng = np.random.default_rng(7)
    start = rng.uniform(LOWER, UPPER)
    sit = motion.resolve("sit", ROBOT)
    player = MotionPlayer(ROBOT, sit, start)
    first = player.step()
    assert np.abs(first - start).max() < 0.01  # a smooth start from the pose it found
    halfway = player.plan.trajectory.at(player.duration / 2)
    assert np.allclose(halfway, (start + motion.key_angles(sit, ROBOT)[0]) / 2)  # minimum jerk
    while not player.done:
        player.step()
    assert np.allclose(player.targets, motion.key_angles(sit, ROBOT)[-1])


def test_walking_takes_over_at_the_standing_pose_within_the_speed_limit():
    lie = motion.key_angles(motion.resolve("lie", ROBOT), ROBOT)[-1]
    player = MotionPlayer(ROBOT, motion.to_standing(ROBOT, GAIT), lie)
    while not player.done:
        player.step()
    assert np.allclose(player.targets, STANDING)
    engine = motion.walking_engine(ROBOT, GAIT, player.targets)
    first = engine.step((0.1, 0.0, 0.0))
    assert np.all(np.abs(first - STANDING) <= LIMIT * engine.frame + 1e-12)


def test_stand_ends_at_the_default_gaits_standing_pose():
    stand = motion.key_angles(motion.resolve("stand", ROBOT), ROBOT)[-1]
    assert np.allclose(stand, STANDING, atol=2e-3)


def test_mirror_swaps_the_sides():
    kick = motion.resolve("kick-forward", ROBOT)
    mirrored = motion.mirror(kick, ROBOT)
    angles, back = motion.key_angles(kick, ROBOT), motion.key_angles(mirrored, ROBOT)
    assert np.allclose(back.reshape(-1, 4, 3)[:, [1, 0, 3, 2]], angles.reshape(-1, 4, 3), atol=1e-9)
    assert motion.mirror(mirrored, ROBOT).poses == kick.poses


def test_how_a_body_lies_picks_its_get_up():
    def torso(roll: float, pitch: float = 0.0) -> np.ndarray:
        return np.r_[0.0, 0.0, 0.05, quaternion(0.0, pitch, roll)]

    assert motion.lying(torso(0.1)) is None
    assert motion.lying(torso(np.pi / 2)) == "side"
    assert motion.lying(torso(np.pi)) == "back"
    assert motion.get_up(ROBOT, torso(np.pi / 2)).name == "get-up-from-side"
    assert motion.get_up(ROBOT, torso(-np.pi / 2)).name == "get-up-from-side (mirrored)"
    assert motion.get_up(ROBOT, torso(np.pi)).name == "get-up-from-back"
    assert motion.get_up(ROBOT, torso(0.0)) is None
    # Nearer the side than the back (a fall often leaves it rolled 110-130°): the side get-up.
    assert motion.get_up(ROBOT, torso(np.radians(125))).name == "get-up-from-side"
    # On its back turned towards its left: the back get-up mirrored, to roll over the left side.
    assert motion.get_up(ROBOT, torso(-np.radians(150))).name == "get-up-from-back (mirrored)"
    assert motion.get_up(ROBOT, torso(np.radians(150))).name == "get-up-from-back"
    # On its head, nose down (pitch > 0 in REP-103), or tail down: the front get-up, whatever
    # small roll the decomposition gives.
    assert motion.lying(torso(0.05, np.radians(72))) == "front"
    assert motion.lying(torso(-0.05, np.radians(72))) == "front"
    assert motion.lying(torso(0.0, -np.radians(72))) == "rear"
    assert motion.get_up(ROBOT, torso(-0.05, np.radians(72))).name == "get-up-from-front"


# -- on the simulated body (a few seconds of physics each) ---------------------------------------


def test_sit_puts_the_rear_down_with_the_robot_upright():
    result, _, _ = simulate(ROBOT, motion.resolve("sit", ROBOT), hold=0.5)
    assert abs(result.roll) < np.radians(5)
    assert np.radians(-40) < result.pitch < np.radians(-15)  # nose up, rear low
    assert result.height < 0.7 * result.standing_height
    assert result.paws_loaded[:2] == [True, True]  # front paws on the floor
    assert not result.standing


def _stand_up_from_lie(robot: robots.Robot, standing: np.ndarray):
    """`stand` played on a simulated robot put down in `lie`'s last key pose: (MotionResult,
    Played, the height it stands at in `standing`)."""
    from quadgait.sim.backend import SimulatedBackend

    backend = SimulatedBackend(robot)
    backend.start(standing)
    height = float(backend.body.stand_height[0])
    backend.reset(motion.key_angles(motion.resolve("lie", robot), robot)[-1])
    start = backend.read().joints
    player = MotionPlayer(robot, motion.resolve("stand", robot), start)
    played = motion.play(backend, player, hold=0.5)
    return motion.measure_played(robot, player, played, height, start), played, height


def test_stand_from_lying_down_ends_standing_in_the_gaits_pose():
    result, played, _ = simulate(ROBOT, motion.resolve("lie", ROBOT), hold=0.3)
    assert result.height < 0.35 * result.standing_height and not result.standing
    # From the sim's lying robot: play `stand` from the joints it lies with.
    stood, played, height = _stand_up_from_lie(ROBOT, STANDING)
    assert stood.standing and stood.upright
    assert stood.height == pytest.approx(height, rel=0.05)
    assert np.allclose(played.states[-1].joints, STANDING, atol=0.05)
    assert max(np.array(stood.target_peak_speed) / stood.speed_limit) <= 1 + 1e-9


def test_the_go1_sits_lies_down_and_stands_up_again():
    sat, _, _ = simulate(GO1, motion.resolve("sit", GO1), hold=0.5)
    assert abs(sat.roll) < np.radians(5)
    assert np.radians(-35) < sat.pitch < np.radians(-15)  # nose up, rear low
    assert sat.height < 0.6 * sat.standing_height and not sat.standing
    assert sat.paws_loaded[:2] == [True, True]
    lay, _, _ = simulate(GO1, motion.resolve("lie", GO1), hold=0.5)
    assert lay.upright and abs(lay.pitch) < np.radians(5)
    assert lay.height < 0.3 * lay.standing_height  # the trunk, 114 mm tall, 1 cm off the floor
    # From the simulated Go1 lying there: `stand` from the joints it lies with.
    standing = motion.standing_pose(GO1, gait_module.resolve(GO1.default_gait, GO1))
    stood, _, height = _stand_up_from_lie(GO1, standing)
    assert stood.standing and stood.upright
    assert stood.height == pytest.approx(height, rel=0.05)


def test_the_pupper_lies_down_in_its_rest_pose_and_stands_up_level_from_it():
    """`lie` ends in the rest pose a user puts the Pupper in before a safe start (its servos
    report no position); `stand` must lift it from there without tipping it over."""
    lay, played, _ = simulate(PUPPER, motion.resolve("lie", PUPPER), hold=0.5)
    assert lay.upright and abs(lay.pitch) < np.radians(3) and abs(lay.roll) < np.radians(3)
    assert lay.height == pytest.approx(0.025, abs=0.003)  # the 50 mm frame flat on the floor
    rest = motion.key_angles(motion.resolve("lie", PUPPER), PUPPER)[-1]
    assert np.allclose(played.states[-1].joints, rest, atol=0.05)
    standing = motion.standing_pose(PUPPER, gait_module.resolve(PUPPER.default_gait, PUPPER))
    stood, played, height = _stand_up_from_lie(PUPPER, standing)
    assert stood.standing and stood.upright
    assert stood.height == pytest.approx(height, rel=0.05)
    tilts = np.array([yaw_roll_pitch(state.torso[3:7])[1:] for state in played.states])
    assert np.abs(tilts).max() < np.radians(5)  # level all the way up, not over its nose
    assert max(np.array(stood.target_peak_speed) / stood.speed_limit) <= 1 + 1e-9


def test_kick_forward_swings_a_front_paw_forward_and_back_while_upright():
    result, played, _ = simulate(ROBOT, motion.resolve("kick-forward", ROBOT), hold=0.5)
    assert result.standing
    tilts = np.array([yaw_roll_pitch(state.torso[3:7])[1:] for state in played.states])
    assert np.abs(tilts).max() < np.radians(15)
    paws = motion.paw_in_body_frame(ROBOT, np.array([state.joints for state in played.states]))
    forward = paws[:, 0, 0]  # fl's x in the body frame, as the servos hold it
    assert forward.max() - forward[0] > 0.04  # forward by more than 4 cm
    assert abs(forward[-1] - forward[0]) < 0.005  # and back


def test_get_up_from_side_stands_the_robot_up():
    result, played, _ = simulate(
        ROBOT, motion.resolve("get-up-from-side", ROBOT), lying="side", hold=0.5
    )
    first_roll = yaw_roll_pitch(played.states[0].torso[3:7])[1]
    assert abs(first_roll) > np.radians(60)  # it did start on its side
    assert result.standing
