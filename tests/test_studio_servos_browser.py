"""The studio's Servos tab in Chromium, as a Pupper's builder uses it: the real `quadgait robot
--backend pupper` in its own process, driving the stand-in pigpiod through the real pigpio
client, the studio on it (`quadgait studio --robot`, in its own process as a user starts it:
in this one its work would hold up the stand-in daemon's replies, which a real pigpiod, a C
program, never waits for), and a person calibrating a joint from the page, then saving; on a
simulated robot the tab says there is nothing to calibrate."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeout

from quadgait.hardware import pupper
from quadgait.hardware.servo_guide import reference_pose
from quadgait.link import RobotClient, RobotError
from quadgait.studio.scene import LoadingNote
from standins.pigpiod import StandInPigpiodProcess
from studio_browser import (  # noqa: F401 - pytestmark: the skip mark
    LIGHT,
    PAGE_TIMEOUT,
    PATIENCE,
    eventually,
    free_port,
    open_studio,
    pytestmark,
    robot_pixels,
    screenshot,
)
from test_hardware_robot import CALIBRATION, EXAMPLE, ROBOT, angles_sent, robot_command, start


@pytest.fixture
def pupper_robot(tmp_path):
    """The robot command on a copy of the example servo file, and the port it listens on."""
    servos = tmp_path / "my-servos.yaml"
    shutil.copy(EXAMPLE, servos)
    # As a user runs it: the control loop at real-time priority where the system allows it,
    # and the stand-in daemon in a process of its own, at real-time priority too (pigpiod, a C
    # program, answers in microseconds; a browser rendering in software beside them, or this
    # process driving it, would otherwise hold either up past the watchdog, as they did). Even
    # so a CI run's loop went 98 ms without a frame beside the suite's browsers ("no frame for
    # 98 ms", limp before the guide started), so the watchdog here is the longest `--watchdog`
    # allows: this test is the guide's, the watchdogs have theirs (test_hardware_pupper.py).
    with StandInPigpiodProcess(tmp_path / "pigpiod.json") as daemon:
        command = [
            arg
            for arg in robot_command(daemon, "--servos", str(servos), "--watchdog", "500")
            if arg != "--no-realtime-priority"
        ]
        process, line = start(command, tmp_path, "listening on")
        try:
            yield daemon, int(line.rsplit(":", 1)[1]), servos, process
        finally:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.communicate(timeout=60)
                except subprocess.TimeoutExpired:
                    process.kill()


def start_studio(robot_port: int, cwd) -> tuple[subprocess.Popen, str]:
    """`quadgait studio --robot 127.0.0.1:PORT --light plain` and the URL it says to open (the
    plain light: this machine's Chromium draws WebGL in software, `studio_browser.LIGHT`)."""
    command = [sys.executable, "-m", "quadgait", "studio", "--robot", f"127.0.0.1:{robot_port}"]
    command += ["--light", LIGHT]
    studio, line = start([*command, "--port", str(free_port())], cwd, "open http")
    return studio, line.split("open ", 1)[1].split()[0]


def test_a_builder_calibrates_a_pupper_from_the_studio_and_saves(browser, pupper_robot, tmp_path):
    daemon, port, servos, process = pupper_robot
    studio, url = start_studio(port, tmp_path)
    client = RobotClient("127.0.0.1", port, name="test", timeout=PATIENCE)
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    page.set_default_timeout(PAGE_TIMEOUT)
    try:
        page.goto(url)
        page.get_by_text("β power ratio").wait_for()
        # The real robot measures no torso: the 3D view still shows it, standing on the floor
        # (counted once the robot has stopped: decoding pictures in this process would hold up
        # the stand-in daemon's replies).
        page.wait_for_timeout(3000)
        # A loaded machine draws the first 3D frame later: the page says so until it has.
        page.get_by_text(LoadingNote.TITLE).first.wait_for(state="hidden", timeout=PAGE_TIMEOUT)
        page.wait_for_timeout(500)
        drawn = page.screenshot()
        page.get_by_role("tab", name="Servos").click()
        page.get_by_text("Lift the robot so its paws hang free").wait_for()
        page.get_by_role("button", name="Start calibration").click()
        try:
            page.get_by_text("Joint 1 of 12").wait_for()
        except PlaywrightTimeout:  # say why: a fresh-clone run under load timed out here, unsaid
            screenshot(page, "servos-not-started")
            fault = client.get_state()["fault"]
            body = page.inner_text("body")[-800:]
            raise AssertionError(
                f"the guide did not start; fault {fault!r}; the page: {body!r}"
            ) from None
        page.get_by_text("fl_abductor (abductor) at +0°").wait_for()
        page.get_by_text("calibrating its servos").wait_for()
        with pytest.raises(RobotError) as refused:
            client.set_command(0.1, 0.0, 0.0)  # no walking while the legs are calibrated
        assert refused.value.code == "calibrating"

        page.get_by_role("button", name="+5", exact=True).click()
        page.get_by_text("fl_abductor moved +5° (+5.0° in all)").wait_for()
        page.get_by_role("button", name="Test move").click()
        page.get_by_text("tested: which way did it turn?").wait_for()
        page.get_by_role("button", name="as said").click()
        page.get_by_text("direction confirmed").wait_for()
        # Away to another tab and back: the guide is where it was.
        page.get_by_role("tab", name="Gait").click()
        page.get_by_role("tab", name="Servos").click()
        page.get_by_text("Joint 1 of 12").wait_for()
        screenshot(page, "servos-1280")
        for joint in range(2, 13):
            page.get_by_role("button", name="Next joint").click()
            page.get_by_text(f"Joint {joint} of 12").wait_for()
        page.get_by_role("button", name="Next joint").click()
        page.get_by_text("All twelve joints done").wait_for()
        page.get_by_role("button", name="Save and stand").click()
        page.get_by_text("cannot be compared here").wait_for()  # PWM servos measure nothing
        page.get_by_text(str(servos.resolve())).wait_for()
        page.get_by_role("button", name="Start calibration").wait_for()  # calibrate again

        written = pupper.load_calibration(servos, ROBOT)
        moved = written.joints["fl_abductor"].neutral - CALIBRATION.joints["fl_abductor"].neutral
        assert moved == pytest.approx(-np.radians(5.0), abs=1e-6)  # its neutral angle moved
        assert servos.with_name("my-servos.yaml.bak").read_text() == EXAMPLE.read_text()
        eventually(
            lambda: "calibrating its servos" not in page.inner_text("body"),
            what="the status back to walking",
        )
        client.set_command(0.1, 0.0, 0.0)  # the robot walks again
        assert client.get_state()["fault"] is None  # the servos were driven throughout
    finally:
        page.close()
        client.close()
        studio.send_signal(signal.SIGINT)
        try:
            studio.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            studio.kill()
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 0, output
    assert robot_pixels(drawn) > 500
    # The servo turned 5° further at the same commanded angle: read through the file the robot
    # started with, its pulses said the reference pose with fl_abductor 5° on.
    sent = angles_sent(daemon)
    nudged = reference_pose(ROBOT)
    nudged[0] += np.radians(5.0)
    assert np.abs(sent - nudged).max(axis=1).min() < 0.02
    assert np.abs(sent - reference_pose(ROBOT)).max(axis=1).min() < 0.02  # before the nudge


def test_on_a_simulated_robot_the_servos_tab_says_what_to_do_instead(browser, running):
    page = open_studio(browser, running.studio)
    try:
        page.get_by_role("tab", name="Servos").click()
        page.get_by_text("Servo calibration is for a real robot").wait_for()
        page.get_by_text("quadgait robot --robot pupper --backend pupper").wait_for()
        assert page.get_by_role("button", name="Start calibration").count() == 0
    finally:
        page.close()
