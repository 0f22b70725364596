"""`quadgait robot --backend pupper` as a user runs it: the real command in its own process,
driving the stand-in pigpiod through the real pigpio client, driven over the protocol like
the simulated robot; Ctrl-C lies it down and leaves every pin off."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import motion, robots
from quadgait.hardware import pupper
from quadgait.hardware.servos import rest_pose
from quadgait.link import RobotClient
from standins.pigpiod import StandInPigpiod

ROBOT = robots.load("pupper")
EXAMPLE = Path(__file__).parent.parent / "docs" / "examples" / "pupper-servos.yaml"
CALIBRATION = pupper.load_calibration(EXAMPLE, ROBOT)
PINS = [CALIBRATION.joints[name].pin for name in ROBOT.joint_names]


def robot_command(daemon: StandInPigpiod, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "quadgait",
        "robot",
        "--robot",
        "pupper",
        "--backend",
        "pupper",
        "--pigpio",
        f"127.0.0.1:{daemon.port}",
        "--port",
        "0",
        "--gaits-dir",
        "robot-gaits",
        "--no-realtime-priority",
        *extra,
    ]


def angles_sent(daemon: StandInPigpiod) -> np.ndarray:
    """The joint angles each complete frame of duty cycles stood for (frames, 12)."""
    duties = daemon.named("PWM")
    by_pin: dict[int, list[int]] = {pin: [] for pin in PINS}
    for command in duties:
        if command.p1 in by_pin:
            by_pin[command.p1].append(command.p2)
    frames = min(len(values) for values in by_pin.values())
    cycles = np.array([[by_pin[pin][i] for pin in PINS] for i in range(frames)], dtype=float)
    driven = cycles[np.all(cycles > 0, axis=1)]  # not the pulses off at connect and at the end
    return np.array(
        [pupper.angles_of(CALIBRATION, pupper.pulses_of(CALIBRATION, c)) for c in driven]
    )


def read_line(process: subprocess.Popen, seconds: float = 240.0) -> str:
    """The process's next line of output, waiting at most `seconds` for it. (Not by select()
    on the pipe, as before: lines that came in one read wait in the text buffer, where select()
    does not see them, so a process that wrote three lines at once and went quiet "said
    nothing" after the first. Under load, when the test wakes late and lines come together,
    the robot's start waited so: 234 and 247 s in two suite runs, the second failing.)"""
    line: list[str] = []
    reader = threading.Thread(target=lambda: line.append(process.stdout.readline()), daemon=True)
    reader.start()
    reader.join(seconds)
    assert line, f"the robot said nothing in {seconds:g} s"
    return line[0]


def start(command: list[str], cwd, said: str) -> tuple[subprocess.Popen, str]:
    """Run `command` (output to a pipe) until it says `said`: the process and that line."""
    process = subprocess.Popen(
        command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        line = read_line(process)
        while said not in line:
            assert process.poll() is None, line
            line = read_line(process)
    except BaseException:
        process.kill()
        raise
    return process, line


def test_the_robot_command_starts_safely_walks_on_request_and_lies_down_on_ctrl_c(tmp_path):
    with StandInPigpiod() as daemon:
        process, line = start(
            robot_command(daemon, "--servos", str(EXAMPLE), "--watchdog", "250"),
            tmp_path,
            "listening on",
        )
        try:
            port = int(line.rsplit(":", 1)[1])
            # --watchdog reached the daemon's script: pins off after 250 ms without a heartbeat.
            (script,) = daemon.scripts.values()
            assert ("CMP", (("n", 250_000),)) in script.steps
            # Listening only after the safe start: from the rest pose to the standing pose.
            started = angles_sent(daemon)
            standing = motion.standing_pose(ROBOT, gait_module.resolve(ROBOT.default_gait, ROBOT))
            resolution = 0.02  # rad: pigpiod's 5 µs steps and the duty cycle's integer
            assert np.abs(started[0] - rest_pose(ROBOT)).max() < 0.2
            assert np.abs(started[-1] - standing).max() < resolution

            with RobotClient("127.0.0.1", port, name="test", timeout=30) as client:
                assert client.info["robot"] == "pupper"
                client.set_command(0.1, 0.0, 0.0)
                time.sleep(1.5)
                state = client.get_state()
                assert state["fault"] is None
                assert state["applied"][0] > 0.0
            walking = angles_sent(daemon)
            assert len(walking) > len(started) + 50
            assert np.ptp(walking[len(started) :], axis=0).max() > 0.1  # the legs stepped

            process.send_signal(signal.SIGINT)
            output, _ = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
        assert process.returncode == 0, output
        assert all(daemon.duty(pin) == 0 for pin in PINS)  # limp
        lying = angles_sent(daemon)
        assert np.abs(lying[-1] - rest_pose(ROBOT)).max() < resolution  # after the lie motion
        assert "safe stop" in output or "lying down" in output


def test_a_broken_servo_file_is_refused_before_anything_reaches_the_daemon(tmp_path):
    broken = tmp_path / "servos.yaml"
    text = EXAMPLE.read_text()
    pin = CALIBRATION.joints["fl_knee"].pin
    broken.write_text(text.replace(f"pin: {pin},", "pin: 40,", 1))
    assert broken.read_text() != text
    with StandInPigpiod() as daemon:
        done = subprocess.run(
            robot_command(daemon, "--servos", str(broken)),
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=60,
        )
        missing = subprocess.run(
            robot_command(daemon), cwd=tmp_path, capture_output=True, text=True, timeout=60
        )
        assert daemon.commands == []
    assert done.returncode == 2, done.stderr
    assert "fl_knee" in done.stderr and "pin" in done.stderr and "Traceback" not in done.stderr
    assert missing.returncode != 0 and "--servos" in missing.stderr


@pytest.mark.parametrize(
    "extra, words",
    [
        (("--backend", "pupper", "--watchdog", "5"), "20..500 ms"),
        (("--backend", "pupper", "--watchdog", "nan"), "20..500 ms"),
        (("--backend", "pupper", "--watchdog", "fast"), "milliseconds"),
        (("--backend", "sim", "--watchdog", "200"), "simulated robot has none"),
    ],
)
def test_a_watchdog_the_robot_cannot_keep_is_refused_naming_the_allowed_range(
    extra, words, tmp_path
):
    command = [sys.executable, "-m", "quadgait", "robot", "--port", "0", *extra]
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert words in done.stderr and "--watchdog" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="POSIX")
def test_the_robot_command_says_what_backends_it_has():
    shown = subprocess.run(
        [sys.executable, "-m", "quadgait", "robot", "--help"], capture_output=True, text=True
    ).stdout
    for word in ("--backend", "pupper", "dynamixel", "--servos", "--pigpio"):
        assert word in shown
