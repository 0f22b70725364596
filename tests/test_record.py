"""MCAP recordings (quadgait.record): what they hold, that Foxglove can read them, that they
survive a killed recorder, and that the reader and `quadgait replay` say what is wrong."""

import functools
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from quadgait import gait as gait_module
from quadgait import record, robots
from quadgait.cli import main
from quadgait.gait_arrays import GaitArrays
from quadgait.record import recorder as recorder_module
from quadgait.record.channels import SCHEMAS, TOPICS
from quadgait.sim import run as sim_run
from quadgait.tune import report

NAMES = [f"joint{i}" for i in range(12)]
SETTINGS = {"robot": "ers210", "frame": 0.008}

# Each Foxglove schema and the fields its panels look for.
FOXGLOVE_FIELDS = {
    "foxglove.FrameTransforms": {"transforms"},
    "foxglove.PosesInFrame": {"timestamp", "frame_id", "poses"},
}
FRAME_TRANSFORM_FIELDS = {
    "timestamp",
    "parent_frame_id",
    "child_frame_id",
    "translation",
    "rotation",
}


@pytest.fixture(scope="module")
def ers210():
    return robots.load("ers210")


@pytest.fixture(scope="module")
def walked(tmp_path_factory, ers210):
    """`quadgait walk --record run.mcap`, and the same run's own recording in memory."""
    path = tmp_path_factory.mktemp("walk") / "run.mcap"
    argv = ["walk", "--seconds", "1.2", "--settle", "0.4", "--vx", "0.1", "--record", str(path)]
    assert main([*argv, "--json"]) == 0
    gait = gait_module.resolve(ers210.default_gait, ers210)
    _, recording = sim_run.walk(ers210, gait, (0.1, 0.0, 0.0), 1.2, 0.4, record=True)
    return path, recording


def mcap_messages(path: Path) -> tuple[dict, dict]:
    """topic -> (schema, channel) and topic -> [decoded messages], with the mcap reader."""
    with open(path, "rb") as file:
        reader = make_reader(file)
        summary = reader.get_summary()
        channels = {
            channel.topic: (summary.schemas[channel.schema_id], channel)
            for channel in summary.channels.values()
        }
        messages: dict[str, list] = {}
        for _, channel, message in reader.iter_messages(log_time_order=True):
            messages.setdefault(channel.topic, []).append(json.loads(message.data))
    return channels, messages


def test_a_walk_recording_has_every_channel_json_with_its_json_schema_named_as_foxglove_expects(
    walked,
):
    path, _ = walked
    channels, messages = mcap_messages(path)
    assert set(channels) == set(TOPICS)
    for topic, (schema, channel) in channels.items():
        assert channel.message_encoding == "json"
        assert schema.encoding == "jsonschema"
        assert schema.name == TOPICS[topic]
        body = json.loads(schema.data)
        assert body == SCHEMAS[schema.name] and body["title"] == schema.name
        assert body["type"] == "object"
        for message in messages.get(topic, []):  # every message has what its schema lists
            assert set(message) <= set(body["properties"]), topic
        assert set(FOXGLOVE_FIELDS.get(schema.name, ())) <= set(body["properties"])
    transform = json.loads(channels["/tf"][0].data)["properties"]["transforms"]["items"]
    assert transform["title"] == "foxglove.FrameTransform"
    assert set(transform["properties"]) == FRAME_TRANSFORM_FIELDS
    first = messages["/tf"][0]["transforms"]
    assert [(t["parent_frame_id"], t["child_frame_id"]) for t in first] == [
        ("world", "body"),
        ("world", "body_odometry"),
    ]
    assert set(first[0]["rotation"]) == {"x", "y", "z", "w"}
    assert messages["/paws"][0]["frame_id"] == "world"
    assert len(messages["/paws"][0]["poses"]) == 4
    gait = messages["/gait"]
    assert len(gait) == 1 and gait[0]["source"] == "quadgait walk"
    assert gait[0]["parameters"]["period"] > 0


def test_a_walk_recordings_values_are_the_runs_own(walked, ers210):
    path, recording = walked
    _, messages = mcap_messages(path)
    frames = len(recording.time)
    joint_states = messages["/joint_states"]
    assert len(joint_states) == frames
    assert joint_states[0]["name"] == list(ers210.joint_names)
    position = np.array([m["position"] for m in joint_states])
    np.testing.assert_allclose(position, recording.joints, rtol=0, atol=1e-9)
    torso = np.array(
        [
            [t["translation"][a] for a in "xyz"]
            for m in messages["/tf"]
            for t in m["transforms"]
            if t["child_frame_id"] == "body"
        ]
    )
    np.testing.assert_allclose(torso, recording.torso[:, :3], rtol=0, atol=1e-9)

    run = record.read(path)
    assert run.complete and run.dropped == 0 and len(run) == frames
    np.testing.assert_allclose(run.time, recording.time, rtol=0, atol=1e-9)
    for name in ("joints", "targets", "speeds", "torques", "torso", "paws", "commanded"):
        np.testing.assert_allclose(
            getattr(run, name), getattr(recording, name), rtol=0, atol=1e-9, err_msg=name
        )
    np.testing.assert_allclose(run.applied, recording.applied, rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.scale, recording.scale, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(run.contacts, recording.contacts)
    np.testing.assert_array_equal(run.frame_index, np.arange(frames))
    assert run.settings["robot"] == "ers210" and run.settings["frame"] == recording.frame
    assert run.settings["timestep"] == recording.timestep
    assert run.settings["floor_friction"] == recording.floor_friction
    assert run.settings["variation"]["strength"] == 1.0
    assert run.gaits[0].name == ers210.default_gait and run.gait_at(1.0) is run.gaits[0]
    assert np.all(np.abs(run.roll) < 0.3) and np.all(np.isfinite(run.pitch))
    assert run.odometry[-1, 0] > 0.05  # the applied command carried it forward
    assert run.at(0.5) == round(0.5 / 0.008)


def test_plain_mujoco_fed_a_walk_recordings_servo_controls_replays_the_run(walked, tmp_path):
    path, _ = walked
    run = record.read(path)
    steps = round(run.settings["frame"] / run.settings["timestep"])
    assert run.controls.shape == (len(run), steps, 12)
    assert np.isnan(run.controls[0]).all()  # the standing start: no frame ended there
    _, messages = mcap_messages(path)
    assert messages["/servo_controls"][0]["step"] == pytest.approx(run.settings["timestep"])
    xml = tmp_path / "ers210.xml"
    assert main(["export", "mjcf", "-o", str(xml)]) == 0
    model = mujoco.MjModel.from_xml_path(str(xml))
    data = mujoco.MjData(model)
    data.qpos[:7], data.qpos[7:] = run.torso[0], run.joints[0]
    for row in range(1, len(run)):
        for controls in run.controls[row]:
            data.ctrl[:12] = controls  # 12-23: the back-EMF dampers take none
            mujoco.mj_step(model, data)
        np.testing.assert_allclose(data.qpos[:7], run.torso[row], rtol=0, atol=1e-6)
        np.testing.assert_allclose(data.qpos[7:], run.joints[row], rtol=0, atol=1e-6)
    assert run.torso[-1, 0] > run.torso[0, 0] + 0.02  # it walked: the replay is not of a pose


def test_the_npz_form_stays_for_numpy_users(tmp_path):
    path = tmp_path / "run.npz"
    assert main(["walk", "--seconds", "0.3", "--settle", "0.1", "--record", str(path)]) == 0
    with np.load(path) as data:
        assert data["joints"].shape[1] == 12 and data["timestep"] == 0.002


def test_the_tuners_verification_recording_holds_that_runs_own_values(tmp_path, ers210):
    gait = gait_module.resolve(ers210.default_gait, ers210)
    path = tmp_path / "fast.verification.mcap"
    recording, described = report.record_verification(ers210, gait, "forward", 7, path, seconds=1.5)
    assert "first fresh robot" in described
    run = record.read(path)
    channels, _ = mcap_messages(path)
    assert {topic: schema.name for topic, (schema, _) in channels.items()} == TOPICS
    np.testing.assert_allclose(run.joints, recording.joints, rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.torso, recording.torso, rtol=0, atol=1e-9)
    assert run.gaits[0].source == "quadgait tune (verification)"
    # The run is one of the verification's: its fresh robot at the first physics condition.
    condition = report.VERIFY_PHYSICS[0]
    assert run.settings["timestep"] == condition.timestep
    assert run.settings["floor_friction"] == condition.friction
    assert run.settings["variation"]["floor"]["kind"] == condition.floor  # its uneven floor
    assert run.settings["variation"]["strength"] != 1.0  # a drawn robot, not the nominal one
    arrays = GaitArrays.of(ers210, [gait])
    from quadgait import feasibility

    largest = feasibility.largest_command(
        arrays, feasibility.step_limits(ers210, arrays), "forward"
    )
    np.testing.assert_allclose(run.commanded[-1], largest[0], atol=1e-12)


def test_quadgait_tune_writes_its_verification_recording_beside_the_report(tmp_path, monkeypatch):
    verify, record_verification = report.verify, report.record_verification
    # Verification as the command runs it, on one robot and short runs, to stay quick.
    monkeypatch.setattr(report, "verify", functools.partial(verify, robots=1, seconds=1.5))
    monkeypatch.setattr(
        report, "record_verification", functools.partial(record_verification, seconds=1.5)
    )
    output = tmp_path / "best.yaml"
    tune = ["tune", "--quiet", "--batch", "2", "--robots", "1", "--seconds", "1.5"]
    assert main([*tune, "--trials", "2", "--finalists", "1", "-o", str(output)]) == 0
    recording = tmp_path / "best.verification.mcap"
    run = record.read(recording)
    assert run.gaits[0].parameters == gait_module.load(output).model_dump(mode="json")
    written = json.loads((tmp_path / "best.report.json").read_text())
    assert written["verification_recording"]["path"] == str(recording)
    assert "best.verification.mcap" in (tmp_path / "best.report.md").read_text()


def test_replay_physics_of_a_walk_departs_from_the_recorded_path_by_almost_nothing(walked, capsys):
    path, recording = walked
    assert main(["replay", "--physics", str(path), "--json"]) == 0
    replayed = json.loads(capsys.readouterr().out)
    assert replayed["frames"] == len(recording.time) and replayed["missing_frames"] == 0
    assert replayed["max_departure"] < 1e-6 and replayed["final_departure"] < 1e-6
    assert main(["replay", "--physics", str(path)]) == 0
    assert "departs from the recorded one by at most" in capsys.readouterr().out


def test_replay_of_a_recording_with_dropped_frames_holds_the_targets_and_says_how_many(
    walked, tmp_path, ers210
):
    path, _ = walked
    run = record.read(path)
    gappy = tmp_path / "gappy.mcap"
    with record.Recorder(gappy, ers210.joint_names, run.settings, start_ns=0) as recorder:
        for row in [r for r in range(len(run)) if r % 10 != 5]:
            recorder.frame(
                run.time[row], run.joints[row], run.targets[row], torso=run.torso[row], index=row
            )
    from quadgait.cli.replay import physics_replay

    replayed = physics_replay(record.read(gappy))
    assert replayed["missing_frames"] == len(range(5, len(run), 10))
    # A held target every 10 frames, and the servo catches up two frames' step at the next:
    # close, not equal (it was 2 cm with the servo before issue 19, which damped every move)
    assert replayed["max_departure"] < 0.04


# -- the recorder: off the caller's thread, bounded, killed, failing -----------------------------


def frame_arrays(index: int) -> dict:
    """A frame of made-up values, distinct per frame."""
    base = np.linspace(-1.0, 1.0, 12) + index * 1e-3
    return {
        "joints": base,
        "targets": base + 0.5,
        "speeds": base * 2,
        "torques": base * 3,
        "torso": np.array([index * 1e-3, 0.0, 0.12, 1.0, 0.0, 0.0, 0.0]),
        "odometry": (index * 1e-3, 0.0, index * 0.01),
        "paws": np.full((4, 3), float(index)),
        "contacts": np.array([1, 0, 0, 1], dtype=bool),
        "commanded": (0.2, 0.0, 0.0),
        "applied": (0.1, 0.0, 0.0),
        "scale": 0.5,
    }


def test_a_recorder_round_trips_every_field_and_every_gait_change_with_its_source(tmp_path):
    path = tmp_path / "made.mcap"
    recorder = record.Recorder(path, NAMES, SETTINGS, start_ns=1_700_000_000_000_000_000)
    gait = gait_module.preset("trot")
    recorder.gait(0.0, gait, "quadgait robot")
    for index in range(900):  # 7.2 s: odometry turns more than once, several chunks
        recorder.frame(
            index * 0.008,
            index=index,
            compute=1e-4,
            late=index == 3,
            overruns=int(index >= 3),
            **frame_arrays(index),
        )
        if index == 400:
            recorder.gait(index * 0.008, gait.replace(period=0.4), "studio")
    summary = recorder.close()
    assert summary == record.RecordingSummary(str(path), 900, 0, None)
    run = record.read(path)
    assert len(run) == 900
    expected = [frame_arrays(i) for i in range(900)]
    for name in ("joints", "targets", "speeds", "torques", "torso", "paws", "contacts"):
        np.testing.assert_allclose(getattr(run, name), [e[name] for e in expected], atol=1e-9)
    np.testing.assert_allclose(run.odometry, [e["odometry"] for e in expected], atol=1e-9)
    np.testing.assert_allclose(run.scale, 0.5)
    assert run.late.sum() == 1 and run.overruns[-1] == 1
    assert [(g.source, g.parameters["period"]) for g in run.gaits] == [
        ("quadgait robot", gait.period),
        ("studio", 0.4),
    ]
    assert run.gait_at(3.0).source == "quadgait robot" and run.gait_at(3.3).source == "studio"
    np.testing.assert_allclose(run.time[:3], [0.0, 0.008, 0.016], atol=1e-12)


def test_a_frame_costs_the_caller_a_copy_and_a_full_buffer_drops_and_counts(tmp_path, monkeypatch):
    slow = recorder_module.channels.encode_frame
    writer_free = threading.Event()

    def stuck(*arguments):
        writer_free.wait()  # the writer is stuck until the caller has sent all its frames
        return slow(*arguments)

    monkeypatch.setattr(recorder_module.channels, "encode_frame", stuck)
    recorder = record.Recorder(tmp_path / "full.mcap", NAMES, SETTINGS, buffer_frames=10)
    kept = []

    def caller() -> None:
        kept.extend(recorder.frame(index * 0.008, **frame_arrays(index)) for index in range(100))

    sending = threading.Thread(target=caller)
    sending.start()
    sending.join(timeout=30)
    # Never waits for the writer: all 100 frames were taken (or dropped) while it was stuck.
    assert not sending.is_alive() and not writer_free.is_set()
    assert recorder.dropped == kept.count(False) > 50
    writer_free.set()  # the writer catches up; later frames are kept again
    deadline = time.monotonic() + 30
    while recorder.frames < kept.count(True) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert all(recorder.frame((100 + i) * 0.008, **frame_arrays(i)) for i in range(5))
    summary = recorder.close()
    assert summary.frames + summary.dropped == 105 and summary.error is None
    run = record.read(tmp_path / "full.mcap")
    assert len(run) == summary.frames and run.dropped == summary.dropped
    assert run.frame_index[-1] == 104  # the frame numbers show the gap


KILLED_WRITER = """
import sys, time
import numpy as np
from quadgait import record
recorder = record.Recorder(sys.argv[1], [f"j{i}" for i in range(12)],
                           {"robot": "ers210", "frame": 0.008}, chunk_seconds=1.0, start_ns=0)
for index in range(300):  # 2.4 s of frames: chunks close at 1 s and 2 s
    angles = np.full(12, index * 1e-3)
    recorder.frame(index * 0.008, angles, angles + 1.0, index=index)
while recorder.frames < 300:
    time.sleep(0.01)
print("written", flush=True)
time.sleep(60)
"""


def test_a_recorder_killed_with_sigkill_leaves_a_file_readable_to_its_last_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    program = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(KILLED_WRITER), str(path)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert program.stdout.readline().strip() == "written"
    finally:
        program.send_signal(signal.SIGKILL)
        program.wait()
    assert program.returncode == -signal.SIGKILL
    # The mcap library's own reader reads the complete chunks, then meets the cut end.
    messages = 0
    with open(path, "rb") as file, pytest.raises(Exception):  # noqa: B017
        for record_ in StreamReader(file, validate_crcs=True).records:
            messages += type(record_).__name__ == "Message"
    assert messages > 0
    with pytest.raises(record.RecordingError, match="truncated"):
        record.read(path)
    run = record.read(path, allow_truncated=True)
    assert not run.complete
    assert 125 <= len(run) < 300  # at least the first second, not the open chunk
    np.testing.assert_array_equal(run.frame_index, np.arange(len(run)))
    np.testing.assert_allclose(run.joints[:, 0], np.arange(len(run)) * 1e-3, atol=1e-12)


def test_an_unwritable_path_or_a_full_disk_at_the_start_is_an_error_at_open(tmp_path):
    with pytest.raises(record.RecordingError, match=r"cannot record to .*No such file"):
        record.Recorder(tmp_path / "no" / "such" / "folder.mcap", NAMES, SETTINGS)
    if os.path.exists("/dev/full"):
        with pytest.raises(record.RecordingError, match="No space left on device"):
            record.Recorder("/dev/full", NAMES, SETTINGS)


def test_walk_refuses_an_unwritable_recording_before_it_runs(tmp_path, capsys, monkeypatch):
    walked = []  # "before it runs": the walk is never started (not "within 5 s", a timing)

    def walk(*arguments, **options):
        walked.append(arguments)
        raise AssertionError("walked before refusing the recording")

    monkeypatch.setattr(sim_run, "walk", walk)
    target = str(tmp_path / "missing" / "run.mcap")
    assert main(["walk", "--seconds", "30", "--record", target]) == 2
    assert "cannot record to" in capsys.readouterr().err
    assert not walked


def test_a_full_disk_later_stops_the_recording_is_reported_and_never_raised_into_the_loop(
    tmp_path, monkeypatch
):
    write = recorder_module._DirectFile.write

    def disk_fills(self, data):
        if self.position > 20_000:
            raise OSError(28, "No space left on device")
        return write(self, data)

    monkeypatch.setattr(recorder_module._DirectFile, "write", disk_fills)
    path = tmp_path / "full-disk.mcap"
    recorder = record.Recorder(path, NAMES, SETTINGS, chunk_seconds=0.1)
    for index in range(400):
        recorder.frame(index * 0.008, **frame_arrays(index))  # never raises
    deadline = time.monotonic() + 10
    while recorder.error is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert "No space left on device" in str(recorder.error)
    assert recorder.frame(9.0, **frame_arrays(0)) is False
    summary = recorder.close()
    assert summary.error is recorder.error and "stopped after" in str(summary.error)
    run = record.read(path, allow_truncated=True)  # what reached the disk is readable
    assert 0 < len(run) < 400


# -- the reader and replay: clear errors ---------------------------------------------------------


def test_a_file_that_is_not_mcap_or_empty_or_missing_is_a_clear_error(tmp_path, capsys):
    text = tmp_path / "notes.mcap"
    text.write_text("just some notes\n")
    with pytest.raises(record.RecordingError, match="not an MCAP file"):
        record.read(text)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(record.RecordingError, match="is empty"):
        record.read(empty)
    with pytest.raises(record.RecordingError, match="no such file"):
        record.read(tmp_path / "absent.mcap")
    assert main(["replay", "--physics", str(text)]) == 2
    assert "not an MCAP file" in capsys.readouterr().err


def test_a_broken_or_truncated_recording_is_a_clear_error_naming_what_is_wrong(
    walked, tmp_path, capsys
):
    path, _ = walked
    data = bytearray(path.read_bytes())
    broken = tmp_path / "broken.mcap"
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)  # inside a chunk: its checksum fails
    broken.write_bytes(bytes(data))
    with pytest.raises(record.RecordingError, match="broken MCAP file"):
        record.read(broken)
    assert main(["replay", "--physics", str(broken)]) == 2
    assert "broken MCAP file" in capsys.readouterr().err

    with open(path, "rb") as file:
        last_chunk = make_reader(file).get_summary().chunk_indexes[-1].chunk_start_offset
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: last_chunk + 100])  # in the middle of the last chunk
    with pytest.raises(record.RecordingError, match="truncated"):
        record.read(cut)
    assert main(["replay", "--physics", str(cut)]) == 2
    assert "truncated" in capsys.readouterr().err
    assert main(["replay", "--physics", "--allow-truncated", str(cut), "--json"]) == 0
    replayed = json.loads(capsys.readouterr().out)
    assert 0 < replayed["frames"] < len(record.read(path))
    assert replayed["max_departure"] < 1e-6
    early = tmp_path / "early.mcap"
    early.write_bytes(path.read_bytes()[: last_chunk // 2])  # inside the first chunk
    with pytest.raises(record.RecordingError, match="before its first complete chunk"):
        record.read(early, allow_truncated=True)


def test_a_foreign_mcap_file_is_a_clear_error_naming_its_channels(tmp_path, capsys):
    foreign = tmp_path / "ros.mcap"
    with open(foreign, "wb") as file:
        writer = Writer(file)
        writer.start()
        schema = writer.register_schema("std_msgs/String", "jsonschema", b"{}")
        channel = writer.register_channel("/chatter", "json", schema)
        writer.add_message(channel, 1, b'{"data": "hello"}', 1)
        writer.finish()
    with pytest.raises(record.RecordingError, match=r"not a quadgait recording.*/chatter"):
        record.read(foreign)
    assert main(["replay", "--physics", str(foreign)]) == 2
    assert "not a quadgait recording" in capsys.readouterr().err


def test_replay_json_without_physics_is_refused_naming_physics(walked, capsys):
    # Without --physics, `quadgait replay` serves the studio (tests/test_studio_replay.py).
    path, _ = walked
    assert main(["replay", "--json", str(path)]) == 2
    assert "--physics" in capsys.readouterr().err


def test_the_foxglove_layout_plots_only_topics_and_fields_the_recordings_have():
    layout = json.loads((Path(__file__).parents[1] / "docs" / "foxglove-layout.json").read_text())
    paths = []
    for panel, config in layout["configById"].items():
        paths += [entry["value"] for entry in config.get("paths", [])]
        if panel.startswith("RawMessages"):
            paths.append(config["topicPath"])
    assert len(paths) > 10
    for path in paths:
        topic, *fields = path.split(".")
        assert topic in TOPICS, path
        node = SCHEMAS[TOPICS[topic]]
        for field in fields:
            node = node["properties"][field.split("[")[0]]
            if "[" in field:
                node = node["items"]
        assert (
            node.get("type") in ("number", "boolean", "integer", ["number", "null"]) or not fields
        )
    assert layout["configById"]["3D!robot"]["followTf"] == "body"
