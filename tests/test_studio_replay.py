"""The studio on a recording (`quadgait replay run.mcap`) and its Record button, without a browser.

The replay's session plays a recording back as telemetry: each message carries the recorded
row, the gait in force follows the time shown, a jump gives the page the time before it. The
Record button asks the simulated robot, through the session's sender thread, and the file it
records reads back with `quadgait.record.read`.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import record
from quadgait.cli import main
from quadgait.studio import Studio
from quadgait.studio import replay as replay_module
from quadgait.studio.launch import SimulatedRobot
from quadgait.studio.recording import recording_text
from quadgait.studio.replay import ReplaySession, telemetry_at
from quadgait.studio.timeline import readout
from replay_recording import trot_then_pace
from studio_browser import eventually


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> tuple[Path, float]:
    path = tmp_path_factory.mktemp("replay") / "trot-then-pace.mcap"
    return path, trot_then_pace(path)


@pytest.fixture
def session(recording):
    played = ReplaySession(record.read(recording[0]))
    seen: dict = {"telemetry": [], "gaits": [], "seeks": []}
    played.on_telemetry = seen["telemetry"].append
    played.on_gait = lambda gait, changed: seen["gaits"].append(gait.name)
    played.on_seek = seen["seeks"].append
    played.seen = seen
    played.start()
    yield played
    played.close()


def test_a_telemetry_message_carries_the_recorded_row(recording) -> None:
    run = record.read(recording[0])
    row = 100
    message = telemetry_at(run, row, ReplaySession(run).gait)
    assert message["time"] == pytest.approx(run.time[row])
    assert message["frame"] == run.frame_index[row]
    np.testing.assert_allclose(message["torso"], run.torso[row], atol=1e-12)
    np.testing.assert_allclose(message["joints"], run.joints[row], atol=1e-12)
    np.testing.assert_allclose(message["applied"], run.applied[row], atol=1e-12)
    assert message["measured"] is None  # measured by the page from the poses, as for a robot


def test_the_first_pose_is_shown_at_once_and_nothing_moves_until_play(session) -> None:
    eventually(lambda: session.seen["telemetry"], 5, "the first pose")
    time.sleep(0.3)
    assert len(session.seen["telemetry"]) == 1 and session.time == session.start_time


def test_the_gait_in_force_follows_the_time_shown(session, recording) -> None:
    _, change = recording
    assert session.gait.name == "trot"
    session.seek(change + 0.5)
    eventually(lambda: session.gait.name == "pace", 5, "the pace after the change")
    assert session.seen["gaits"] == ["pace"]
    session.seek(change - 0.5)
    eventually(lambda: session.gait.name == "trot", 5, "the trot before it")
    assert readout(session, session.time, session.row(), False).count("trot") == 1


def test_a_jump_gives_the_page_the_time_before_it(session) -> None:
    session.seek(2.0)
    eventually(lambda: session.seen["seeks"] and session.time == 2.0, 5, "the jump")
    history = session.seen["seeks"][-1]
    times = [message["time"] for message in history]
    assert times == sorted(times) and times[0] == 0.0 and times[-1] < 2.0
    assert len(history) == pytest.approx(2.0 * session.rate, abs=2)  # at the telemetry rate
    assert session.seen["telemetry"][-1]["time"] == pytest.approx(2.0, abs=session.frame)


def test_a_step_moves_one_recorded_frame_and_pauses(session) -> None:
    session.seek(1.0)
    eventually(lambda: session.time == 1.0, 5)
    row = session.row()
    session.play()
    session.step(1)
    eventually(lambda: session.row() == row + 1, 5, "one frame on")
    assert not session.playing
    session.step(-2)
    eventually(lambda: session.row() == row - 1, 5, "two frames back")


def test_playing_moves_at_the_chosen_speed_and_stops_at_the_end(recording, monkeypatch) -> None:
    """The playback's clock (the replay's `time.monotonic`) is one the test moves: at 4x,
    0.5 s of it are 2 s of recording, however late the playback's thread runs on a loaded
    machine. Guards against a playback that ignores the speed or counts its ticks."""
    clock = [1000.0]
    monkeypatch.setattr(replay_module, "time", SimpleNamespace(monotonic=lambda: clock[0]))
    session = ReplaySession(record.read(recording[0]))
    session.start()  # its clock from the start: the one above
    try:
        eventually(lambda: session.time == session.start_time, 5, "at the start")
        session.set_speed(4.0)
        session.play()
        time.sleep(0.2)  # the playback ticks on with its clock standing still: nothing moves
        assert session.playing and session.time == session.start_time
        clock[0] += 0.5
        eventually(lambda: session.time > session.start_time, 5, "the clock's 0.5 s played")
        assert session.time == pytest.approx(session.start_time + 2.0, abs=1e-9)
        clock[0] += 100.0
        eventually(lambda: not session.playing, 5, "the end")
        assert session.time == session.end_time
        session.play()  # at the end: from the start again
        eventually(lambda: session.time < 1.0, 5, "playing again from the start")
    finally:
        session.close()


def test_the_replay_studio_shows_the_gait_read_only_and_no_record_button(recording) -> None:
    path, change = recording
    studio = Studio(port=0, session=ReplaySession(record.read(path)))  # 0: a free port
    try:
        panel = studio.panel
        assert studio.recording is None
        assert all(control.disabled for control in panel._sending())
        studio.replay.seek(change + 0.3)
        eventually(lambda: panel.preset.value == "pace", 5, "the pace shown")
        phi = next(s for p, s in panel.sliders.items() if p.field == "diagonal_phase")
        assert phi.value == pytest.approx(0.5)  # the trot's is 0
        eventually(lambda: len(studio.live.samples) > 30, 5, "the plots' history")
        assert "pace" in studio.timeline.readout.content
        assert studio.timeline.slider.value == pytest.approx(change + 0.3, abs=0.01)
        # The command asked for then, on the Drive sliders (read only) and in the figures.
        assert studio.replay.command == pytest.approx((0.05, 0.0, 0.3))
        eventually(lambda: panel.drive["wz"].value == pytest.approx(0.3), 5, "wz shown")
        studio.figures.draw()  # from step limits computed here: no robot sends them
        assert {"stroke", "steps"} <= set(studio.figures.rebuilds)
    finally:
        studio.close()


def test_a_recording_without_a_gait_replays_and_says_none_was_recorded(recording, tmp_path):
    run = record.read(recording[0])
    bare = tmp_path / "no-gait.mcap"
    recorder = record.Recorder(bare, run.joint_names, {"robot": "ers210", "frame": 0.008})
    for row in range(20):
        recorder.frame(run.time[row], run.joints[row], run.targets[row], torso=run.torso[row])
    assert recorder.close().error is None
    played = ReplaySession(record.read(bare))
    assert "no gait recorded" in readout(played, 0.0, 0, False)
    assert played._message(10)["torso"] == pytest.approx(run.torso[10].tolist())


def modified_recording(recording, path: Path) -> Path:
    """The recorded frames of `recording` walked by the ERS-210's own trot as changed in the
    studio (β 0.62, then 0.6), then by the pace as loaded."""
    run = record.read(recording[0])
    tuned = gait_module.preset("ers210-trot")
    recorder = record.Recorder(path, run.joint_names, {"robot": "ers210", "frame": 0.008})
    recorder.gait(0.0, tuned.replace(power_ratio=0.62), "start")
    recorder.gait(0.1, tuned.replace(power_ratio=0.6), "studio")
    recorder.gait(0.2, gait_module.preset("pace"), "studio")
    for row in range(40):
        recorder.frame(run.time[row], run.joints[row], run.targets[row], torso=run.torso[row])
    assert recorder.close().error is None
    return path


def test_a_replay_says_modified_while_the_recorded_gait_was_changed(recording, tmp_path):
    played = ReplaySession(record.read(modified_recording(recording, tmp_path / "m.mcap")))
    assert played.gait.name == "ers210-trot" and played.modified  # changed before recording
    played._show(0.15, jumped=False)
    assert played.gait.power_ratio == 0.6 and played.modified
    assert "gait **ers210-trot** (modified) since 0.10 s" in readout(played, 0.15, 18, False)
    played._show(0.25, jumped=False)
    assert played.gait.name == "pace" and not played.modified  # loaded as shipped
    assert "gait **pace** since 0.20 s" in readout(played, 0.25, 31, False)


def test_replay_of_a_broken_file_is_a_clear_error_and_status_2(tmp_path, capsys) -> None:
    broken = tmp_path / "broken.mcap"
    broken.write_text("not a recording")
    assert main(["replay", str(broken)]) == 2
    error = capsys.readouterr().err
    assert "not an MCAP file" in error and "Traceback" not in error


def test_replay_help_explains_both_forms(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["replay", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "studio" in out and "--physics" in out and "--port" in out


def test_quadgait_replay_serves_the_studio_on_a_recording_and_prints_its_url(recording) -> None:
    # Port 0: a free port, which the line names (one probed free could be taken meanwhile).
    command = [sys.executable, "-m", "quadgait", "replay", str(recording[0]), "--port", "0"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert process.stdout is not None
        line = ""
        deadline = time.monotonic() + 60
        while "open http" not in line and time.monotonic() < deadline:
            line = process.stdout.readline()
            assert line, "quadgait replay ended early"
        served = re.search(r"http://127\.0\.0\.1:\d+", line)
        assert served and "378 frames" in line, line
        with urllib.request.urlopen(served.group(0), timeout=60) as page:
            assert page.status == 200
    finally:
        process.terminate()
        assert process.wait(timeout=60) == 0  # SIGTERM: a clean stop


# -- the Record button -----------------------------------------------------------------------------


def test_the_record_line_says_file_frames_dropped_and_a_refusal_in_red() -> None:
    running = {"path": "robot-recordings/a.mcap", "frames": 12, "dropped": 0, "error": None}
    assert "a.mcap" in recording_text(running, None, None)
    assert "12 frames, 0 dropped" in recording_text(running, None, None)
    refused = recording_text(None, None, "a recording runs already")
    assert "color:" in refused and "a recording runs already" in refused
    assert "quadgait replay robot-recordings/a.mcap" in recording_text(None, running, None)


def test_the_record_button_records_the_simulated_robot(tmp_path) -> None:
    robot = SimulatedRobot(
        port=0, gaits_dir=str(tmp_path / "gaits"), recordings_dir=str(tmp_path / "runs")
    )
    studio = Studio("127.0.0.1", robot.port, port=0)
    button = studio.recording
    try:
        studio.drive(0.1, 0.0, 0.0)
        button.click()
        eventually(lambda: button.status is not None, 10, "recording", lambda: button.error)
        assert button.button.label == "Stop recording"
        eventually(lambda: button.status["frames"] > 100, 10, "frames recorded")
        button.click()
        eventually(lambda: button.last is not None, 10, "the recording stopped")
        assert button.button.label == "Record" and button.status is None
        path = Path(button.last["path"])
        if not path.is_absolute():
            path = Path.cwd() / path
        assert path.parent == tmp_path / "runs"
        run = record.read(path)
        assert len(run) == button.last["frames"] - button.last["dropped"] > 100
        assert run.paw_frame == "body" and run.gaits[0].name == studio.session.gait.name
        # The robot's refusal (no recording runs) shows, in red, under the button.
        studio.session.outbox.put(action=("stop_recording", {}))
        eventually(lambda: button.error is not None, 10, "the refusal")
        assert "color:" in button.text.content
        # A robot's recording (paws in the body frame) replays: torso and joints are enough.
        played = ReplaySession(run)
        message = played._message(len(run) // 2)
        assert message["torso"] is not None and len(message["joints"]) == 12
    finally:
        studio.close()
        robot.close()
