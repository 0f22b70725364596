"""One body, one measurement: what `quadgait walk` and the robot link measure agrees."""

import numpy as np
import pytest

from quadgait import gait, measure, robots
from quadgait.command import Command
from quadgait.link.robot import Controller
from quadgait.posture import quaternion
from quadgait.sim import run
from quadgait.sim.backend import SimulatedBackend

ERS210 = robots.load("ers210")


def poses(xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    return np.column_stack([xy, np.full(len(yaw), 0.1), quaternion(yaw, np.zeros_like(yaw))])


def test_a_body_walking_a_circle_has_its_own_forward_speed_and_turn_rate():
    frame, speed, rate = 0.008, 0.2, 0.5  # m/s along the heading, rad/s
    time = np.arange(400) * frame
    yaw = rate * time
    # An arc of radius speed / rate, started at the origin facing +x.
    xy = np.column_stack([np.sin(yaw), 1 - np.cos(yaw)]) * speed / rate
    vx, vy, wz = measure.body_velocity(poses(xy, yaw), time)
    assert vx == pytest.approx(speed, rel=1e-3)
    assert vy == pytest.approx(0.0, abs=2e-3 * speed)  # the chord leans left by half a frame
    assert wz == pytest.approx(rate, rel=1e-9)


def test_a_body_walking_sideways_facing_backwards_moves_to_its_left():
    frame = 0.008
    time = np.arange(100) * frame
    xy = np.column_stack([np.zeros_like(time), -0.1 * time])  # -y in the world
    vx, vy, wz = measure.body_velocity(poses(xy, np.full_like(time, np.pi)), time)
    assert (vx, vy, wz) == pytest.approx((0.0, 0.1, 0.0), abs=1e-12)


def test_the_body_track_keeps_whole_gait_periods_and_says_nothing_before_half_a_window():
    track = measure.BodyTrack()
    track.fit_to_period(0.3)  # at least 0.8 s: three periods
    assert track.window == pytest.approx(0.9)
    time = np.arange(200) * 0.008
    walked = poses(np.column_stack([0.05 * time, np.zeros_like(time)]), np.zeros_like(time))
    for t, pose in zip(time[:50], walked[:50], strict=True):
        track.add(t, pose)
    assert track.velocity() is None  # 0.39 s seen of a 0.9 s window
    for t, pose in zip(time[50:], walked[50:], strict=True):
        track.add(t, pose)
    assert track.velocity() == pytest.approx((0.05, 0.0, 0.0), abs=1e-12)
    assert not track.add(time[-1], walked[-1])  # no time passed: ignored
    track.add(0.0, walked[0])  # the clock started again
    assert track.velocity() is None


def test_the_robot_link_measures_the_same_run_as_quadgait_walk():
    walk_gait, command = gait.resolve(ERS210.default_gait, ERS210), np.array([0.08, 0.0, 0.2])
    seconds, settle, frame = 2.0, 1.0, ERS210.motion_frame
    result, recording = run.walk(ERS210, walk_gait, command, seconds, settle, record=True)

    controller = Controller(ERS210, walk_gait, SimulatedBackend(ERS210), realtime=False)
    controller.track.window = seconds - settle
    ramp_frames = round(settle / frame) // 2  # `walk` ramps the command up as it settles
    torso = []
    for index in range(round(seconds / frame)):
        ramp = min(1.0, (index + 1) / ramp_frames)
        controller.command = Command(*(command * ramp))
        controller.step_frame()
        torso.append(controller.state.torso)
    # One body: the same physics, frame by frame ...
    np.testing.assert_allclose(np.array(torso), recording.torso[1:], atol=1e-12)
    # ... one measurement: the link's measured speed is `walk`'s (rounded to 1e-6 for JSON).
    measured = controller._snapshot()["measured"]
    assert measured == pytest.approx([result.vx, result.vy, result.wz], abs=1e-6)
    assert result.vx > 0.02 and result.wz > 0.05  # it did walk and turn
    # The joint speeds and torques reported are one physics step's sample, within the limits
    # `walk` measured over the run.
    state = controller.state
    assert np.all(np.abs(state.torques) <= np.array(result.torque_limit) * (1 + 1e-6))
    assert np.all(np.isfinite(state.speeds))


def test_the_studio_shows_the_velocity_the_robot_measured():
    from quadgait.studio.live import LiveData

    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210), realtime=False)
    controller.command = Command(vx=0.1, wz=0.3)
    live = LiveData(ERS210)
    for index in range(300):
        controller.step_frame()
        if index % 6 == 0:  # the studio's telemetry comes at about 20 Hz
            telemetry = controller._snapshot()
            sample = live.add(telemetry)
    assert telemetry["measured"] is not None
    assert sample.measured == pytest.approx(tuple(telemetry["measured"]))


def test_the_walked_path_leaves_the_strides_sway_out():
    track = measure.BodyTrack()
    track.fit_to_period(0.25)
    time = np.arange(1001) * 0.008  # 8 s at 0.05 m/s forward, swaying ±10 mm at 4 Hz
    xy = np.column_stack([0.05 * time, 0.01 * np.sin(2 * np.pi * 4 * time)])
    for t, pose in zip(time, poses(xy, np.zeros_like(time)), strict=True):
        track.add(t, pose)
    assert track.walked == pytest.approx(0.4, abs=0.0125)  # the sway's path would add 0.64 m
    track.clear()
    assert track.walked == 0.0
