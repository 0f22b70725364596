"""The robot link: a simulated robot served over loopback TCP, and clients good and bad."""

from __future__ import annotations

import asyncio
import contextlib
import json
import socket
import threading
import time

import numpy as np
import pytest

from quadgait import calibration, gait, robots
from quadgait.link import RobotClient, RobotError
from quadgait.link.robot import Controller
from quadgait.link.server import RobotServer
from quadgait.sim.backend import SimulatedBackend

ERS210 = robots.load("ers210")

PATIENCE = 60.0
"""Seconds a test waits for something the robot does by itself (a reply, frames, telemetry):
a liveness deadline, long enough for a shared, loaded machine, never a speed target. Speeds
are measured by bench/bench_link.py, not asserted here."""


def connect(port: int, **options) -> RobotClient:
    """A client that waits `PATIENCE` for each reply (the client's own default is 5 s)."""
    return RobotClient(port=port, timeout=PATIENCE, **options)


def until(check, what: str) -> None:
    """Wait until `check()` holds, for at most `PATIENCE` seconds."""
    deadline = time.monotonic() + PATIENCE
    while not check():
        assert time.monotonic() < deadline, f"not within {PATIENCE:g} s: {what}"
        time.sleep(0.01)


def walk_frames(client: RobotClient, frames: int) -> dict:
    """Wait until the robot has run `frames` more motion frames (however long that takes on
    this machine); the state then."""
    first = client.get_state()["frame"]
    state: dict = {}

    def walked() -> bool:
        state.update(client.get_state())
        return state["frame"] - first >= frames

    until(walked, f"{frames} frames")
    return state


class RunningRobot:
    """A simulated robot with its server, on a background event loop, for one test."""

    def __init__(self, tmp_path, token=None, idle_timeout=30.0):
        self.controller = Controller(
            ERS210, gait.preset("trot"), SimulatedBackend(ERS210), gait_store=tmp_path
        )
        self.server = RobotServer(self.controller, "127.0.0.1", 0, token, idle_timeout)
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        started = asyncio.run_coroutine_threadsafe(self.server.start(), self.loop)
        self.port = started.result(PATIENCE)
        self.controller.start()

    def close(self):
        asyncio.run_coroutine_threadsafe(self.server.close(), self.loop).result(PATIENCE)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(PATIENCE)
        self.controller.stop()

    def raw(self) -> socket.socket:
        return socket.create_connection(("127.0.0.1", self.port), timeout=PATIENCE)


@pytest.fixture
def robot(tmp_path):
    running = RunningRobot(tmp_path)
    yield running
    running.close()


def read_line(connection: socket.socket) -> dict:
    data = b""
    while not data.endswith(b"\n"):
        chunk = connection.recv(65536)
        if not chunk:
            break
        data += chunk
    return json.loads(data.splitlines()[0]) if data else {}


def test_hello_tells_the_protocol_robot_gait_and_limits(robot):
    with connect(robot.port) as client:
        assert client.info["version"] == 1
        assert client.info["robot"] == "ers210"
        assert client.info["gait"]["name"] == "trot"
        assert client.info["limits"]["height"] == [0.05, 0.15]
        assert len(client.info["joint_names"]) == 12


def test_set_gait_changes_the_walking_robot_from_the_frame_it_names(robot):
    with connect(robot.port) as client:
        before = client.get_state()
        result = client.set_gait(beta=0.45)
        assert result["frame"] > before["frame"]
        assert result["gait"]["power_ratio"] == 0.45
        after = client.get_state()
        assert after["gait_parameters"]["power_ratio"] == 0.45
        # A state names the last frame run; the reply, the first frame that uses the change.
        assert after["frame"] >= result["frame"] - 1


def test_a_rejected_value_keeps_the_last_valid_gait(robot):
    with connect(robot.port) as client:
        with pytest.raises(RobotError) as caught:
            client.set_gait(FH=0.3)
        assert caught.value.code == "invalid_gait"
        assert caught.value.field == "front_height"
        assert "0.05 to 0.15" in caught.value.message
        assert client.get_state()["gait_parameters"]["front_height"] == 0.11


def test_a_value_past_every_robots_range_is_told_this_robots_range(robot):
    # FH 1.5 m is outside the range every robot shares (1 mm to 1 m) too: the robot names its
    # own, the one a person can choose within.
    with connect(robot.port) as client:
        for field, value in (("FH", 1.5), ("front_height", 0.0), ("period", 100.0)):
            with pytest.raises(RobotError) as caught:
                client.set_gait(**{field: value})
            assert caught.value.code == "invalid_gait"
            assert caught.value.field in ("front_height", "period")
            assert "outside the ers210 range" in caught.value.message, caught.value.message
        assert client.get_state()["gait_parameters"]["front_height"] == 0.11


def test_set_command_is_applied_and_clipping_reported(robot):
    with connect(robot.port) as client:
        client.set_command(vx=5.0)
        state = walk_frames(client, 1)  # the frame that applies it
        assert state["clipped"] and 0 < state["applied"][0] < 5.0
        client.stop()
        walk_frames(client, 1)
        assert client.get_state()["command"] == [0.0, 0.0, 0.0]


def test_the_state_says_when_the_legs_rest_while_the_gait_clock_runs_on(robot):
    with connect(robot.port) as client:
        client.stop()
        standing = walk_frames(client, 150)  # 1.2 s: three strides of the trot
        later = walk_frames(client, 5)
        assert standing["resting"] == later["resting"] == 1.0
        assert later["phase"] != standing["phase"]  # the clock runs on, the paws stay down
        client.set_command(vx=0.1)
        walking = walk_frames(client, 150)
        assert walking["resting"] == 0.0
        client.stop()


def test_telemetry_arrives_at_about_the_requested_rate_with_finite_targets(robot):
    with connect(robot.port) as client:
        client.subscribe(50)
        messages = list(client.telemetry(limit=10, timeout=PATIENCE))
        assert len(messages) == 10
        frames = [m["frame"] for m in messages]
        assert frames == sorted(frames)
        assert all(np.isfinite(m["targets"]).all() for m in messages)


def test_gaits_saved_on_the_robot_load_back(robot, tmp_path):
    with connect(robot.port) as client:
        client.set_gait(beta=0.42)
        client.save_gait("mine")
        assert (tmp_path / "mine.yaml").exists()
        client.load_gait("trot")
        assert client.get_state()["gait_parameters"]["power_ratio"] == 0.4
        client.load_gait("mine")
        assert client.get_state()["gait_parameters"]["power_ratio"] == 0.42
        names = client.list_gaits()
        assert names["saved"] == ["mine"]
        assert {"walk", "trot", "pace", "bound", "gallop"} <= set(names["shipped"])


def test_state_reports_joint_speeds_and_servo_torques_within_the_limits(robot):
    with connect(robot.port) as client:
        client.set_command(vx=0.15)
        state = walk_frames(client, 60)  # about half a second of walking
    speeds, torques = np.array(state["joint_speeds"]), np.array(state["torques"])
    assert speeds.shape == torques.shape == (12,)
    assert np.abs(speeds).max() > 0.1  # the legs are moving
    # While driving a joint (torque and speed alike in sign) a servo stays under its
    # torque–speed line, stall torque at rest falling to zero at the no-load speed.
    stall = ERS210.joint_array("max_torque").ravel()
    no_load = ERS210.joint_array("no_load_speed").ravel()
    driving = torques * speeds > 0
    line = stall * (1 - np.abs(speeds) / no_load)
    assert (np.abs(torques)[driving] <= line[driving] + 1e-6).all()


@pytest.mark.parametrize(
    ("payload", "code"),
    [
        (b"{nope\n", "bad_json"),
        (b'{"type": "dance", "id": 4}\n', "unknown_type"),
        (b"\xff\xfe\x00junk\n", "bad_encoding"),
        (b'{"type": "set_command", "id": 5, "vx": "fast"}\n', "bad_field"),
    ],
)
def test_malformed_messages_get_an_error_and_the_connection_stays(robot, payload, code):
    connection = robot.raw()
    connection.sendall(payload)
    assert read_line(connection)["error"]["code"] == code
    connection.sendall(b'{"type": "get_state", "id": 9}\n')
    assert read_line(connection)["ok"] is True
    connection.close()


def test_a_line_over_64_kib_is_refused_and_closed_while_others_are_served(robot):
    connection = robot.raw()
    connection.sendall(b"x" * (70 * 1024))
    assert read_line(connection)["error"]["code"] == "line_too_long"
    with connect(robot.port) as client:
        assert client.get_state()["fallen"] is False
    connection.close()


def test_half_a_line_then_a_disconnect_leaves_the_robot_walking(robot):
    connection = robot.raw()
    connection.sendall(b'{"type": "set_com')
    connection.close()
    with connect(robot.port) as client:
        walk_frames(client, 5)  # the loop runs on


def test_a_silent_client_is_closed_after_the_idle_timeout(tmp_path):
    running = RunningRobot(tmp_path, idle_timeout=0.3)
    try:
        connection = running.raw()
        assert read_line(connection)["error"]["code"] == "idle"
    finally:
        running.close()


def test_a_stalled_subscriber_does_not_stall_the_loop_or_others(robot):
    """Guards against a loop or server that waits for a client's socket: with a small receive
    buffer the stalled client's socket is full within a few frames, after which such a loop
    would run no more frames (and another client would get no reply) until the deadline."""
    stalled = socket.socket()
    stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # fills in a few frames
    stalled.settimeout(PATIENCE)
    stalled.connect(("127.0.0.1", robot.port))
    stalled.sendall(b'{"type": "subscribe", "id": 1, "rate": 125}\n')  # never read again
    with connect(robot.port) as client:
        walk_frames(client, 250)  # two seconds of frames at 125 Hz: well past a full buffer
        assert client.get_state()["fallen"] is False
    stalled.close()


def test_many_clients_at_once(robot):
    clients = [connect(robot.port) for _ in range(30)]
    try:
        assert all(client.get_state()["fallen"] is False for client in clients)
    finally:
        for client in clients:
            client.close()


def test_a_token_is_checked_before_anything_else(tmp_path):
    running = RunningRobot(tmp_path, token="s3cret")
    try:
        with pytest.raises((RobotError, ConnectionError)):
            RobotClient(port=running.port)
        with pytest.raises((RobotError, ConnectionError)):
            RobotClient(port=running.port, token="wrong")
        with connect(running.port, token="s3cret") as client:
            assert client.info["robot"] == "ers210"
    finally:
        running.close()


def test_binding_beyond_loopback_needs_a_token(tmp_path):
    controller = Controller(
        ERS210, gait.preset("trot"), SimulatedBackend(ERS210), gait_store=tmp_path
    )
    with pytest.raises(ValueError, match="token"):
        RobotServer(controller, "0.0.0.0", 0)


def test_a_fall_is_reported_and_reset_stands_the_robot_up(robot):
    with connect(robot.port) as client:
        robot.controller.backend.body.torso[0, 3:7] = [0.7071, 0.7071, 0, 0]  # knocked on its side
        until(lambda: client.get_state()["fallen"], "the fall reported")
        client.reset()
        assert client.get_state()["fallen"] is False


def test_a_hundred_clients_at_once_and_a_bounded_soak(robot):
    """100 raw connections, then five clients hammering while the loop runs 250 frames (two
    seconds at 125 Hz): the loop keeps running, nobody is refused, no target is ever NaN, and
    every connection is let go. Guards against a loop that stalls under requests (it would not
    reach the 250 frames) and against connections the server never lets go. How many frames
    overrun under this load is a figure of the machine: `bench/bench_link.py` (its soak)
    measures it; a test on a shared machine cannot bound it."""
    connections = [robot.raw() for _ in range(100)]
    for connection in connections:
        connection.sendall(b'{"type": "get_state", "id": 1}\n')
    assert all(read_line(connection)["ok"] for connection in connections)
    for connection in connections:
        connection.close()

    first = robot.controller.timing.frames
    errors: list[Exception] = []
    answered = [0] * 5
    stop = threading.Event()

    def hammer(seed: int) -> None:
        rng = np.random.default_rng(seed)
        try:
            with connect(robot.port) as client:
                client.subscribe(60)
                while not stop.is_set() or not answered[seed]:
                    client.set_command(*rng.uniform(-0.3, 0.3, 3))
                    state = client.get_state()
                    assert np.isfinite(state["targets"]).all()
                    answered[seed] += 1
        except Exception as error:  # collected for the assertion below
            errors.append(error)

    threads = [threading.Thread(target=hammer, args=(seed,)) for seed in range(5)]
    for thread in threads:
        thread.start()
    try:
        until(lambda: robot.controller.timing.frames - first >= 250 or errors, "250 frames")
    finally:
        stop.set()
        for thread in threads:
            thread.join(PATIENCE)
    assert not errors
    assert all(answered) and not any(thread.is_alive() for thread in threads)
    # the server notices closed connections asynchronously
    until(lambda: robot.server.clients == 0, "every connection let go")


def test_telemetry_carries_odometry_from_the_applied_command(robot):
    with connect(robot.port) as client:
        client.set_command(vx=0.05)
        start = client.get_state()
        later = walk_frames(client, 60)
        elapsed = later["time"] - start["time"]
        travelled = later["odometry"][0] - start["odometry"][0]
        assert travelled == pytest.approx(later["applied"][0] * elapsed, rel=0.05)
        assert later["odometry"][2] == pytest.approx(start["odometry"][2], abs=1e-9)


def test_the_robot_command_serves_on_loopback(tmp_path):
    import re
    import subprocess
    import sys
    from pathlib import Path

    executable = Path(sys.executable).with_name("quadgait")
    process = subprocess.Popen(
        [str(executable), "robot", "--port", "0", "--gaits-dir", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        announced = process.stdout.readline()
        match = re.search(r"listening on 127\.0\.0\.1:(\d+)$", announced.strip())
        assert match, announced
        with connect(int(match.group(1))) as client:
            assert client.info["robot"] == "ers210"
            client.set_command(vx=0.05)
    finally:
        process.terminate()
        process.wait(10)


def test_the_robot_command_refuses_to_bind_beyond_loopback_without_a_token(capsys):
    from quadgait.cli import main

    assert main(["robot", "--host", "0.0.0.0", "--port", "0"]) == 2
    assert "--token" in capsys.readouterr().err


def test_a_quiet_subscriber_is_not_idle(tmp_path):
    # 2 s: time enough for the client's hello to arrive on a loaded machine.
    running = RunningRobot(tmp_path, idle_timeout=2.0)
    try:
        with connect(running.port) as client:
            client.subscribe(25)
            time.sleep(2.5)  # longer than the idle timeout, saying nothing
            assert len(list(client.telemetry(limit=5, timeout=PATIENCE))) == 5
    finally:
        running.close()


def test_the_gait_list_says_which_gaits_this_robot_can_walk_and_why_not(robot):
    with connect(robot.port) as client:
        client.set_gait(beta=0.45)
        client.save_gait("my-trot")
        listing = client.list_gaits()
    entries = {entry["name"]: entry for entry in listing["gaits"]}
    assert entries["my-trot"] == {
        "name": "my-trot", "source": "saved", "walkable": True, "why_not": ""
    }  # fmt: skip
    assert entries["trot"]["walkable"] and entries["trot"]["source"] == "shipped"
    assert not entries["bound"]["walkable"] and "rl_knee" in entries["bound"]["why_not"]
    assert not entries["go1-trot"]["walkable"]
    assert "front_height (FH) = 0.3 m" in entries["go1-trot"]["why_not"]
    assert set(listing["shipped"]) >= {"trot", "bound", "go1-trot"}  # the names, as before


def half_forward() -> dict:
    """A calibration saying the body makes half the commanded forward speed."""
    return {"model": "affine", "coefficients": [[0.5, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}


def test_odometry_goes_through_the_calibration_the_robot_is_given(robot):
    with connect(robot.port) as client:
        assert client.get_calibration()["calibration"]["coefficients"][0] == [1, 0, 0, 0]
        client.set_calibration(half_forward())
        assert client.get_state()["calibrated"] is True
        client.set_command(vx=0.1)
        state = walk_frames(client, 125)  # a second of walking
    x, applied = state["odometry"][0], state["applied"][0]
    # Half the applied speed over the time walked: well under what the command alone says.
    assert 0 < x < 0.6 * applied * state["time"]
    assert 0 < state["walked"] < applied * state["time"]  # the body's own path, measured


@pytest.mark.parametrize(
    ("calibration", "field"),
    [
        ({"model": "affine", "coefficients": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "coefficients"),
        ({"model": "cubic", "coefficients": [[1, 0, 0, 0]] * 3}, "model"),
        ({"coefficients": [[float("1e9"), 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}, "coefficients"),
        ({"coefficients": [[1, 0, 0, 0]] * 3, "speed": 2}, "speed"),
    ],
)
def test_a_bad_calibration_is_refused_naming_the_field_and_the_old_one_stays(
    robot, calibration, field
):
    with connect(robot.port) as client:
        client.set_calibration(half_forward())
        with pytest.raises(RobotError) as refused:
            client.set_calibration(calibration)
        assert refused.value.code == "invalid_calibration"
        assert refused.value.field == field
        assert client.get_calibration()["calibration"]["coefficients"][0][0] == 0.5


def test_a_shipped_calibration_longer_than_a_line_comes_back_whole(robot):
    # The shipped ERS-210 calibrations hold 1920 kernel centres: a reply of some 180 KB, longer
    # than the 64 KiB a request may be (docs/protocol.md).
    shipped = calibration.load(calibration.beside(gait.PRESETS_DIR / "ers210-trot.yaml"))
    with connect(robot.port) as client:
        client.load_gait("ers210-trot")
        reply = client.get_calibration()
        assert client.get_state()["calibrated"] is True
    assert len(json.dumps(reply)) > 64 * 1024
    assert calibration.Calibration.model_validate(reply["calibration"]) == shipped


def test_a_calibration_is_saved_and_loaded_with_its_gait(robot, tmp_path):
    with connect(robot.port) as client:
        client.set_calibration(half_forward())
        client.save_gait("calibrated-trot")
        assert (tmp_path / "calibrated-trot.calibration.yaml").exists()
        client.load_gait("trot")  # a shipped gait with no calibration: plain dead reckoning
        assert client.get_state()["calibrated"] is False
        client.load_gait("calibrated-trot")
        assert client.get_calibration()["calibration"]["coefficients"][0][0] == 0.5
        assert client.get_calibration()["calibration"]["gait"] == "calibrated-trot"


def replies_of(controller: Controller, requests, timeout: float = PATIENCE) -> list[dict]:
    """Submit requests straight to a controller's queue; each reply with when it came, in which
    thread and at which engine frame."""
    answers: list[dict] = []
    done = threading.Event()

    def reply(message: dict) -> None:
        answers.append(
            {
                "message": message,
                "at": time.monotonic(),
                "thread": threading.current_thread().name,
                "frames_run": controller.engine.frame_index,
            }
        )
        if len(answers) == len(requests):
            done.set()

    for request in requests:
        controller.submit(request, reply)
    if controller.realtime and controller._thread is None:
        raise AssertionError("start the controller first")
    done.wait(timeout)
    return answers


def test_a_gait_change_is_committed_between_frames_and_answered_before_the_frame_using_it():
    """Guards against a loop that answers a request only at the next frame's start (where it
    used to sleep between frames): such an answer always says `frame_starts_in_s` 0, one given
    between frames the time left until the next. How soon the answer comes is a figure of
    the machine, measured by `bench/bench_link.py` (set_gait latency, to the frame's start)."""
    from quadgait.link import protocol

    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210))
    controller.start()
    try:
        between_frames = 0
        for number in range(100):
            # Just after a frame starts: the old loop would answer only at the next one.
            frames = controller.engine.frame_index
            while controller.engine.frame_index == frames:
                time.sleep(0.0002)
            beta = 0.44 if number % 2 else 0.45
            request = controller.prepare(
                protocol.Request("set_gait", number, {"gait": {"beta": beta}})
            )
            (answer,) = replies_of(controller, [request])
            result = answer["message"]["result"]
            # Answered in the loop's thread, before the frame it names has run.
            assert answer["thread"] == "control-loop"
            assert answer["frames_run"] == result["frame"] - 1
            assert 0 <= result["frame_starts_in_s"] <= controller.engine.frame
            assert controller.engine.gait.power_ratio == beta  # committed: the next frame uses it
            # Sent during a frame, it is answered as soon as that frame ends, unless the frame
            # overran (a loaded machine) and the next one was due at once.
            between_frames += result["frame_starts_in_s"] > 0
            if number >= 9 and between_frames:
                break
        assert between_frames  # at least one of up to 100: never only at a frame's start
    finally:
        controller.stop()


def test_stepping_frames_by_hand_answers_the_queued_requests_at_the_frame():
    from quadgait.link import protocol

    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210), realtime=False)
    answers: list[dict] = []
    # Not prepared: the loop prepares it itself.
    controller.submit(protocol.Request("set_gait", 1, {"gait": {"beta": 0.45}}), answers.append)
    controller.submit(protocol.Request("set_gait", 2, {"gait": {"FH": 0.3}}), answers.append)
    assert answers == []  # nothing happens between frames without a loop
    controller.step_frame()
    accepted, refused = answers
    assert accepted["result"]["frame"] == 1 and accepted["result"]["frame_starts_in_s"] == 0.0
    assert refused["ok"] is False and refused["error"]["field"] == "front_height"
    assert controller.engine.gait.power_ratio == 0.45  # the last valid gait stays
    assert controller.engine.frame_index == 1


def expected_step_limits(gait_to_walk, limits_of=None) -> dict:
    """What `get_step_limits` must say for a gait running with the step limits of `limits_of`
    (default: its own), computed here with `quadgait.feasibility`."""
    from quadgait.command import DIRECTIONS
    from quadgait.feasibility import largest_command, step_limits
    from quadgait.gait_arrays import GaitArrays

    arrays = GaitArrays.of(ERS210, [gait_to_walk])
    limits = step_limits(ERS210, GaitArrays.of(ERS210, [limits_of or gait_to_walk]))
    return {
        "directions": limits.directions,
        "length": dict(zip(robots.LEG_NAMES, limits.length[0], strict=True)),
        "largest": {name: largest_command(arrays, limits, name)[0] for name in DIRECTIONS},
    }


def assert_step_limits(reply: dict, expected: dict) -> None:
    np.testing.assert_allclose(reply["directions"], expected["directions"], rtol=1e-12)
    assert set(reply["length"]) == set(robots.LEG_NAMES)
    for leg, length in expected["length"].items():
        np.testing.assert_allclose(reply["length"][leg], length, rtol=1e-12)
    assert set(reply["largest"]) == set(expected["largest"])
    for name, command in expected["largest"].items():
        np.testing.assert_allclose(reply["largest"][name], command, rtol=1e-12, atol=1e-15)


def test_the_robot_sends_the_step_limits_it_walks_with_and_counts_each_change(robot, monkeypatch):
    from quadgait.link import robot as robot_module

    # The gait's own limits wait until the test has seen the provisional ones (on a loaded
    # machine any fixed delay could pass before the test asks).
    # (They are computed in the robot's background process: the wait is on the way there.)
    background, seen = robot.controller.background, threading.Event()
    run = background.run

    def after_the_provisional_are_seen(function, *arguments):
        if function is robot_module.step_limits:
            seen.wait(PATIENCE)
        return run(function, *arguments)

    monkeypatch.setattr(background, "run", after_the_provisional_are_seen)
    trot = gait.preset("trot")
    with connect(robot.port) as client, contextlib.ExitStack() as cleanup:
        cleanup.callback(seen.set)
        first = client.get_step_limits()
        assert first["step_limits_id"] == client.info["step_limits_id"]
        assert first["step_limits_id"] == client.get_state()["step_limits_id"]
        assert first["gait"] == "trot" and first["final"] is True
        assert len(first["directions"]) == 36
        assert_step_limits(first, expected_step_limits(trot))

        client.set_gait(beta=0.45)
        provisional = client.get_step_limits()
        assert provisional["step_limits_id"] == first["step_limits_id"] + 1
        assert provisional["final"] is False
        # The old gait's limits, with the new gait's strokes: what the engine runs now.
        changed = trot.replace(beta=0.45)
        assert_step_limits(provisional, expected_step_limits(changed, limits_of=trot))
        seen.set()

        final = provisional

        def refined() -> bool:
            nonlocal final
            final = client.get_step_limits()
            return final["final"]

        until(refined, "the gait's own step limits")
        assert final["step_limits_id"] == provisional["step_limits_id"] + 1
        assert_step_limits(final, expected_step_limits(changed))
        assert client.get_state()["step_limits_id"] == final["step_limits_id"]
        client.subscribe(50)
        (message,) = client.telemetry(limit=1, timeout=PATIENCE)
        assert message["step_limits_id"] == final["step_limits_id"]


def test_a_refused_gait_change_leaves_the_step_limits_as_they_were(robot):
    with connect(robot.port) as client:
        before = client.get_step_limits()
        with pytest.raises(RobotError):
            client.set_gait(FH=0.3)
        after = client.get_step_limits()
    moments = ("frame", "frame_starts_in_s")  # of the reply, not of the limits
    assert {k: v for k, v in after.items() if k not in moments} == {
        k: v for k, v in before.items() if k not in moments
    }
