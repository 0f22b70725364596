"""The walk and the fixed motions (quadgait.conductor): walking finishes its stride before a
motion, a motion hands back at the gait's standing pose, commands are refused while one plays,
and a fallen simulated robot gets up through the physics."""

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import motion, robots
from quadgait.cli.motion import lay_down
from quadgait.command import Command
from quadgait.conductor import Conductor, MotionBusyError, Phase
from quadgait.engine import Engine
from quadgait.posture import yaw_roll_pitch

ROBOT = robots.load("ers210")
GAIT = gait_module.resolve(ROBOT.default_gait, ROBOT)
STANDING = motion.standing_pose(ROBOT, GAIT)
LIMIT = ROBOT.joint_array("max_speed").ravel()
FORWARD = Command(0.1, 0.0, 0.0)


def walking(frames: int, command: Command = FORWARD) -> tuple[Conductor, Engine]:
    """A conductor walking `command` for `frames` frames (no body), and a twin engine that
    walked the same."""
    conductor, twin = Conductor(ROBOT, Engine(ROBOT, GAIT)), Engine(ROBOT, GAIT)
    conductor.set_command(command)
    for _ in range(frames):
        conductor.step(None)
        twin.step(command)
    return conductor, twin


@pytest.mark.parametrize("frames", [1, 17, 40, 63])
def test_the_stride_under_way_ends_when_the_gait_clock_completes_its_period(frames):
    _, engine = walking(frames)
    left = engine.frames_left_in_stride()
    assert 1 <= left <= round(GAIT.period / engine.frame) + 1
    clock = engine.clock
    for _ in range(left - 1):
        engine.step(FORWARD)
        assert engine.clock > clock  # not yet round
        clock = engine.clock
    engine.step(FORWARD)
    assert engine.clock < clock  # the period completed on the last of them


def test_legs_at_rest_have_no_stride_to_finish():
    engine = Engine(ROBOT, GAIT)
    for _ in range(200):  # a zero command: the lift fades out within half a period
        engine.step((0.0, 0.0, 0.0))
    assert engine.resting == 1.0
    assert engine.frames_left_in_stride() == 0


def test_walking_finishes_its_stride_then_the_motion_plays_and_commands_are_refused():
    conductor, twin = walking(30)
    left = twin.frames_left_in_stride()
    conductor.play(motion.resolve("sit", ROBOT))
    assert conductor.phase is Phase.HANDING_OVER
    for _ in range(left):  # still walking, the same targets as the twin's walk
        assert np.array_equal(conductor.step(None), twin.step(FORWARD))
    assert conductor.phase is Phase.PLAYING
    assert conductor.command == Command()  # the motion took over: no command left to walk
    with pytest.raises(MotionBusyError, match="'sit' is playing"):
        conductor.set_command(FORWARD)
    assert conductor.command == Command()  # the refused command changed nothing
    previous = conductor.targets.copy()
    while conductor.phase is Phase.PLAYING:
        targets = conductor.step(None)
        assert np.all(np.abs(targets - previous) <= LIMIT * twin.frame + 1e-12)
        previous = targets.copy()
        status = conductor.status()
        assert status.name == "sit" and 0 < status.progress <= 1
    assert conductor.phase is Phase.HOLDING and conductor.status().done
    sitting = motion.key_angles(motion.resolve("sit", ROBOT), ROBOT)[-1]
    assert np.allclose(conductor.targets, sitting)


def test_a_done_motion_hands_back_to_walking_at_the_standing_pose_on_the_next_command():
    conductor = Conductor(ROBOT, Engine(ROBOT, GAIT))
    conductor.play(motion.resolve("sit", ROBOT))  # at rest: no stride to finish
    assert conductor.phase is Phase.PLAYING
    while conductor.phase is Phase.PLAYING:
        conductor.step(None)
    for _ in range(20):
        held = conductor.step(None)  # held until a command
    assert conductor.phase is Phase.HOLDING
    conductor.set_command(FORWARD)  # taken, kept for when the robot stands
    conductor.step(None)
    assert conductor.phase is Phase.STANDING
    previous = held
    while conductor.phase is Phase.STANDING:
        previous = conductor.targets.copy()
        conductor.step(None)
    assert conductor.phase is Phase.WALKING and conductor.status() is None
    assert np.allclose(previous, STANDING, atol=1e-6)  # walking took over at the standing pose
    walked = conductor.targets
    assert np.all(np.abs(walked - previous) <= LIMIT * conductor.engine.frame + 1e-12)
    assert conductor.command == FORWARD
    for _ in range(30):  # and walks: the joints move, the gait's clock runs
        conductor.step(None)
    assert np.abs(conductor.targets - STANDING).max() > 0.05


def test_stop_motion_goes_to_standing_at_once_then_walks_on_the_next_command():
    conductor = Conductor(ROBOT, Engine(ROBOT, GAIT))
    conductor.play(motion.resolve("wave", ROBOT))
    for _ in range(100):
        conductor.step(None)
    assert conductor.stop_motion() == "wave"
    assert conductor.phase is Phase.STANDING and not conductor.status().done
    while conductor.phase is Phase.STANDING:
        conductor.step(None)
    assert np.allclose(conductor.targets, STANDING, atol=1e-6)
    assert conductor.command == Command()  # standing still until told
    assert conductor.stop_motion() is None  # nothing left to stop
    conductor.set_command(FORWARD)
    assert conductor.phase is Phase.WALKING


def test_stopping_during_the_hand_over_keeps_walking():
    conductor, _ = walking(10)
    conductor.play(motion.resolve("kick-forward", ROBOT))
    assert conductor.stop_motion() == "kick-forward"
    assert conductor.phase is Phase.WALKING and conductor.command == FORWARD


@pytest.mark.parametrize("how", ["side", "back", "front"])
def test_a_fallen_simulated_robot_gets_up_through_the_physics(how):
    """No reset: the body is dropped on its side, its back or its head and must stand by its
    own servos."""
    from quadgait.sim.backend import SimulatedBackend

    engine = Engine(ROBOT, GAIT)
    backend = SimulatedBackend(ROBOT)
    backend.start(engine.targets)
    conductor = Conductor(ROBOT, engine)
    lay_down(backend, how, engine.targets)
    state = backend.read()
    assert state.fallen
    names = set()
    for _ in range(round(20.0 / engine.frame)):  # 20 s of simulated time at most
        backend.write(conductor.step(state))
        backend.advance()
        state = backend.read()
        if conductor.status() is not None:
            names.add(conductor.status().name)
        if conductor.phase is Phase.WALKING and conductor.falls:
            break
    assert conductor.phase is Phase.WALKING and conductor.falls == 1
    assert f"get-up-from-{how}" in names

    def standing(state) -> bool:
        _, roll, pitch = yaw_roll_pitch(state.torso[3:7])
        upright = abs(roll) < np.radians(20) and abs(pitch) < np.radians(20)
        return bool(not state.fallen and upright and state.contacts.all())

    # The get-up ends in the gait's standing pose and the walk takes over at once, while the
    # body may still be rising and rocking onto its paws: within 0.5 s it stands, and over the
    # last second it stands at every frame.
    frames = []
    for _ in range(round(1.5 / engine.frame)):
        backend.write(conductor.step(state))
        backend.advance()
        state = backend.read()
        frames.append(standing(state))
    assert frames.index(True) * engine.frame < 0.5
    assert all(frames[-round(1.0 / engine.frame) :]) and conductor.falls == 1
