"""The robot records its frames: `start_recording`/`stop_recording`, `quadgait robot --record`."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from quadgait import gait, record, robots
from quadgait.cli import main
from quadgait.command import Command
from quadgait.link import RobotError
from quadgait.link.robot import Controller
from quadgait.record import RecordingError
from quadgait.sim.backend import SimulatedBackend
from test_link import PATIENCE, RunningRobot, connect, walk_frames

ERS210 = robots.load("ers210")


def test_every_frame_the_loop_ran_is_in_the_recording_as_it_was(tmp_path):
    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210), realtime=False)
    controller.command = Command(0.1, 0.0, 0.2)
    controller.start_recording(tmp_path / "run.mcap")
    joints, targets, torso, odometry, applied = [], [], [], [], []
    for _ in range(150):
        controller.step_frame()
        joints.append(controller.state.joints.copy())
        targets.append(controller.engine.targets.copy())
        torso.append(controller.state.torso.copy())
        odometry.append(np.array(controller.odometry.pose))
        applied.append(controller.engine.command.copy())
    summary = controller.stop_recording()
    assert summary["frames"] == 150 and summary["dropped"] == 0 and summary["error"] is None
    run = record.read(tmp_path / "run.mcap")
    assert run.complete and len(run) == 150
    np.testing.assert_allclose(run.joints, joints, atol=1e-9)
    np.testing.assert_allclose(run.targets, targets, atol=1e-9)
    np.testing.assert_allclose(run.torso, torso, atol=1e-9)
    np.testing.assert_allclose(run.odometry, odometry, atol=1e-9)
    np.testing.assert_allclose(run.applied, applied, atol=1e-9)
    np.testing.assert_allclose(np.diff(run.time), controller.engine.frame, atol=1e-9)
    assert run.settings["robot"] == "ers210" and run.settings["timestep"] > 0
    assert run.settings["floor_friction"] == ERS210.paw_friction
    assert run.paw_frame == "body"
    assert [change.source for change in run.gaits] == ["start"]
    assert run.gaits[0].parameters == gait.preset("trot").model_dump(mode="json")


def test_a_simulated_robots_recording_carries_what_its_servos_got_and_plain_mujoco_replays_it(
    tmp_path,
):
    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210), realtime=False)
    controller.command = Command(0.1, 0.0, 0.0)
    body = controller.backend.body
    start = np.concatenate((body.torso[0], body.joints[0]))  # standing, at rest: qvel is zero
    controller.start_recording(tmp_path / "run.mcap")
    for _ in range(60):
        controller.step_frame()
    controller.stop_recording()
    run = record.read(tmp_path / "run.mcap")
    steps = round(run.settings["frame"] / run.settings["timestep"])
    assert run.controls.shape == (60, steps, 12) and np.isfinite(run.controls).all()
    xml = tmp_path / "ers210.xml"
    assert main(["export", "mjcf", "-o", str(xml)]) == 0
    model = mujoco.MjModel.from_xml_path(str(xml))
    data = mujoco.MjData(model)
    data.qpos[:] = start
    for row in range(len(run)):  # row t: the state after frame t, its controls those of frame t
        for controls in run.controls[row]:
            data.ctrl[:12] = controls
            mujoco.mj_step(model, data)
        np.testing.assert_allclose(data.qpos[:7], run.torso[row], rtol=0, atol=1e-6)
        np.testing.assert_allclose(data.qpos[7:], run.joints[row], rtol=0, atol=1e-6)
    assert run.torso[-1, 0] > run.torso[0, 0] + 0.01


def test_a_client_records_and_its_gait_changes_are_signed(tmp_path):
    running = RunningRobot(tmp_path)
    running.controller.recordings.directory = tmp_path / "recordings"
    try:
        with connect(running.port, name="tester") as client:
            started = client.start_recording("walk-1")["recording"]
            assert started["path"].endswith("recordings/walk-1.mcap")
            client.set_command(vx=0.1)
            walk_frames(client, 30)  # counted in frames: a loaded machine runs fewer a second
            client.set_gait(beta=0.45)
            walk_frames(client, 30)
            assert client.get_state()["recording"]["frames"] > 0
            summary = client.stop_recording()["recording"]
            assert client.get_state()["recording"] is None
        run = record.read(summary["path"])
        assert len(run) == summary["frames"] > 50
        sources = [change.source for change in run.gaits]
        assert sources == ["start", "tester"]
        assert run.gaits[1].parameters["power_ratio"] == 0.45
        assert run.gait_at(run.time[-1]).parameters["power_ratio"] == 0.45
    finally:
        running.close()


def test_motions_asked_for_and_stopped_are_in_the_recording_with_who_asked(tmp_path):
    running = RunningRobot(tmp_path)
    running.controller.recordings.directory = tmp_path / "recordings"
    try:
        with connect(running.port, name="tester") as client:
            client.start_recording("motions")
            client.play_motion("sit")
            walk_frames(client, 40)
            client.stop_motion()
            walk_frames(client, 10)
            summary = client.stop_recording()["recording"]
        run = record.read(summary["path"])
        events = [(m.event, m.name, m.source) for m in run.motions]
        assert events == [("play", "sit", "tester"), ("stop", "sit", "tester")]
        played = run.motions[0].motion
        assert played["name"] == "sit" and played["robot"] == "ers210" and played["poses"]
        assert 0 <= run.motions[0].time < run.motions[1].time <= run.time[-1] + 0.1
        assert run.channels["/motion"].schema == "quadgait.Motion"
    finally:
        running.close()


def test_recording_requests_the_robot_refuses_leave_it_walking(tmp_path):
    running = RunningRobot(tmp_path)
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("a file where the recordings directory should be")
    try:
        with connect(running.port) as client:
            with pytest.raises(RobotError) as refused:
                client.stop_recording()
            assert refused.value.code == "recording_failed"
            assert "not recording" in str(refused.value)
            with pytest.raises(RobotError) as refused:
                client.request("start_recording", name="../escape")
            assert refused.value.code == "bad_field" and refused.value.field == "name"
            running.controller.recordings.directory = blocker / "recordings"
            with pytest.raises(RobotError) as refused:
                client.start_recording("x")
            assert refused.value.code == "recording_failed"
            assert "cannot make the recordings directory" in str(refused.value)
            running.controller.recordings.directory = tmp_path / "recordings"
            client.start_recording("once")
            with pytest.raises(RobotError, match="already recording"):
                client.start_recording("twice")
            with pytest.raises(RobotError, match="exists already"):
                client.stop_recording()
                client.start_recording("once")
            walk_frames(client, 5)  # still walking
    finally:
        running.close()


def test_a_recording_is_named_by_its_absolute_path_wherever_the_robot_was_started(
    tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    controller = Controller(
        ERS210,
        gait.preset("trot"),
        SimulatedBackend(ERS210),
        realtime=False,
        recordings=Path("robot-recordings"),  # as `quadgait robot` has it by default
    )
    path = controller.recordings.path("walk")
    assert path.is_absolute() and path == tmp_path / "robot-recordings" / "walk.mcap"
    assert controller.start_recording(path)["path"] == str(path)
    controller.stop_recording()


def test_a_robot_with_no_recordings_directory_says_so():
    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210), realtime=False)
    with pytest.raises(RecordingError, match="--recordings-dir"):
        controller.recordings.path(None)


def test_quadgait_robot_record_writes_a_complete_file_when_terminated(tmp_path):
    path = tmp_path / "robot.mcap"
    process = subprocess.Popen(
        [sys.executable, "-m", "quadgait", "robot", "--port", "0", "--record", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        cwd=tmp_path,
    )
    try:
        port = int(re.search(r":(\d+)$", process.stdout.readline().strip()).group(1))
        with connect(port) as client:
            client.set_command(vx=0.1)
            walk_frames(client, 60)
            frames = client.get_state()["recording"]["frames"]
    finally:
        process.terminate()
        process.wait(PATIENCE)
    run = record.read(path)  # complete: the robot finished the file on SIGTERM
    assert run.complete and len(run) >= frames > 10
    assert run.commanded[-1, 0] == pytest.approx(0.1)


def test_an_unwritable_record_path_stops_quadgait_robot_with_a_clear_error(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "quadgait", "robot", "--port", "0", "--record", "/proc/x.mcap"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert result.returncode != 0
    assert "cannot record to /proc/x.mcap" in result.stderr
    assert not Path(tmp_path, "robot-recordings").exists()
