"""A running robot's servo calibration over the protocol (`calibrate_servos`,
`quadgait.link.servo_calibration`): a real robot's servos (test_servo_guide.py's, whose zeros
and directions are wrong) behind the robot's server, calibrated step by step by a client, as
the studio's Servos tab does; while it calibrates the robot neither walks nor plays motions."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait.hardware import ServoBackend
from quadgait.hardware.servo_guide import Guide, reference_pose
from quadgait.hardware.servos import rest_pose
from quadgait.link import RobotError
from quadgait.link.robot import Controller
from quadgait.link.server import RobotServer
from test_link import PATIENCE, RunningRobot, connect, until
from test_servo_guide import ROBOT, MiscalibratedServos


class ServoRobot:
    """A robot on servos with feedback, its guide writing `tmp_path/servos.json`, served on
    loopback. Its moves are instant unless `slow` is set (then real time)."""

    def __init__(self, tmp_path) -> None:
        self.slow = threading.Event()
        true_direction = np.ones(12)
        true_direction[0] = -1.0  # fl_abductor mounted mirrored
        gait = gait_module.resolve(ROBOT.default_gait, ROBOT)
        self.servos = MiscalibratedServos(np.zeros(12), true_direction, start=reference_pose(ROBOT))
        self.body = ServoBackend(ROBOT, self.servos, sleep=self._sleep)
        self.path = tmp_path / "servos.json"
        self.path.write_text('{"before": true}')
        self.controller = Controller(
            ROBOT,
            gait,
            self.body,
            gait_store=tmp_path,
            servo_guide=Guide(ROBOT, self.body, self.path),
        )
        self.server = RobotServer(self.controller, "127.0.0.1", 0)
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.port = asyncio.run_coroutine_threadsafe(self.server.start(), self.loop).result(
            PATIENCE
        )
        self.controller.start()

    def _sleep(self, seconds: float) -> None:
        if self.slow.is_set():
            time.sleep(seconds)

    def close(self) -> None:
        asyncio.run_coroutine_threadsafe(self.server.close(), self.loop).result(PATIENCE)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(PATIENCE)
        self.controller.stop()


@pytest.fixture
def robot(tmp_path):
    running = ServoRobot(tmp_path)
    yield running
    running.close()


def refused(call, code: str, field: str | None = None) -> RobotError:
    with pytest.raises(RobotError) as caught:
        call()
    assert caught.value.code == code, caught.value
    if field is not None:
        assert caught.value.field == field, caught.value
    return caught.value


def test_a_client_calibrates_every_joint_and_the_robot_walks_on_with_it(robot):
    with connect(robot.port) as client:
        assert client.info["servo_calibration"] is True
        client.set_command(0.2, 0.0, 0.0)
        report = client.calibrate_servos("start")["calibration"]
        assert report["started"] and report["index"] == 0 and report["joint"] == "fl_abductor"
        assert "a positive turn moves the fl paw" in report["turn"]
        np.testing.assert_allclose(robot.body.targets, reference_pose(ROBOT), atol=1e-9)
        state = client.get_state()
        assert state["calibrating"] is True and state["command"] == [0.0, 0.0, 0.0]
        # While the guide drives the servos, the loop does not: no walking, no motion.
        frame = state["frame"]
        refused(lambda: client.set_command(0.1, 0.0, 0.0), "calibrating")
        refused(lambda: client.play_motion(name="sit"), "calibrating")
        time.sleep(0.1)
        assert client.get_state()["frame"] == frame  # the engine waits
        np.testing.assert_allclose(robot.body.targets, reference_pose(ROBOT), atol=1e-9)
        client.stop()  # a stop is never refused (and the robot stands still anyway)

        assert client.calibrate_servos("nudge", degrees=2.0)["calibration"]["nudged"] == 2.0
        assert robot.servos.zero[0] == pytest.approx(np.radians(2.0))
        assert client.calibrate_servos("offset", degrees=-1.5)["calibration"]["nudged"] == -1.5
        assert robot.servos.zero[0] == pytest.approx(np.radians(-1.5))
        client.calibrate_servos("test")
        flipped = client.calibrate_servos("confirm", as_expected=False)["calibration"]
        assert flipped["flipped"] and flipped["confirmed"]
        assert robot.servos.direction[0] == -1.0
        error = refused(lambda: client.calibrate_servos("save"), "servo_calibration", "action")
        assert "12 joint(s) left" in error.message
        for joint in range(1, 13):
            report = client.calibrate_servos("next")["calibration"]
            assert report["done"] == joint
        assert report["finished"]
        state = client.get_state()
        assert state["calibrating"] is True

        saved = client.calibrate_servos("save")
        assert saved["calibrating"] is False
        report = saved["calibration"]
        assert report["saved"] == str(robot.path.resolve())
        assert "paw heights" in report["check"]
        written = json.loads(robot.path.read_text())
        assert written["direction"][0] == -1.0
        assert written["zero"][0] == pytest.approx(robot.servos.zero[0])
        assert json.loads(robot.path.with_name("servos.json.bak").read_text()) == {"before": True}
        # The loop drives again, with the new calibration: it walks on a command.
        client.set_command(0.1, 0.0, 0.0)
        until(lambda: client.get_state()["frame"] > frame + 20, "the loop running again")
        assert client.get_state()["calibrating"] is False


def test_cancel_puts_the_calibration_back_and_the_robot_stands(robot):
    with connect(robot.port) as client:
        zero, direction = robot.servos.zero.copy(), robot.servos.direction.copy()
        client.calibrate_servos("start")
        client.calibrate_servos("nudge", degrees=4.0)
        client.calibrate_servos("confirm", as_expected=False)
        client.calibrate_servos("next")
        client.calibrate_servos("nudge", degrees=-3.0)
        assert not np.array_equal(robot.servos.zero, zero)
        cancelled = client.calibrate_servos("cancel")
        assert cancelled["calibrating"] is False and not cancelled["calibration"]["started"]
        np.testing.assert_array_equal(robot.servos.zero, zero)
        np.testing.assert_array_equal(robot.servos.direction, direction)
        assert json.loads(robot.path.read_text()) == {"before": True}  # nothing written
        refused(lambda: client.calibrate_servos("nudge", degrees=1.0), "not_calibrating")
        client.set_command(0.1, 0.0, 0.0)  # accepted again


def test_bad_steps_are_refused_naming_the_field_and_the_robot_keeps_calibrating(robot):
    with connect(robot.port) as client:
        refused(lambda: client.calibrate_servos("fly"), "bad_field", "action")
        refused(lambda: client.calibrate_servos("test"), "not_calibrating", "action")
        client.calibrate_servos("start")
        refused(lambda: client.calibrate_servos("nudge"), "bad_field", "degrees")
        refused(lambda: client.calibrate_servos("nudge", degrees=40.0), "out_of_range", "degrees")
        refused(lambda: client.calibrate_servos("nudge", degrees="2"), "bad_field", "degrees")
        refused(lambda: client.calibrate_servos("confirm"), "bad_field", "as_expected")
        refused(lambda: client.calibrate_servos("next", degrees=1.0), "bad_field", "degrees")
        status = client.calibrate_servos("status")
        assert status["calibrating"] is True and status["calibration"]["nudged"] == 0.0
        assert robot.servos.zero[0] == 0.0  # nothing refused moved a servo
        assert robot.body.fault is None


def test_a_step_while_the_servos_move_is_refused_and_ctrl_c_waits_for_it_then_lies_down(robot):
    robot.slow.set()  # moves in real time: the start's move to the reference pose takes 2 s
    answers: list = []

    def step(client, action: str) -> None:
        try:
            answers.append(client.calibrate_servos(action))
        except (RobotError, ConnectionError, TimeoutError) as error:
            answers.append(error)

    with connect(robot.port) as client, connect(robot.port) as other:
        started = threading.Thread(target=step, args=(client, "start"))
        started.start()
        until(lambda: robot.controller.servo_calibration.busy, "the start under way")
        refused(lambda: other.calibrate_servos("nudge", degrees=1.0), "servo_busy", "action")
        assert other.calibrate_servos("status")["busy"] is True
        started.join(PATIENCE)
        assert answers[0]["calibration"]["started"]
        client.calibrate_servos("test")  # (a second's move)
        test = threading.Thread(target=step, args=(client, "test"))
        test.start()
        until(lambda: robot.controller.servo_calibration.busy, "the test move under way")
        robot.controller.stop()  # Ctrl-C: the move ends, then the robot lies down and goes limp
        assert not robot.controller.servo_calibration._step.is_alive()
    test.join(PATIENCE)  # (its reply is lost with the robot: the connection closed)
    assert isinstance(answers[-1], ConnectionError)
    assert robot.servos.limp_count == 1
    assert robot.body.fault is None  # no watchdog fired while the guide held the pose
    np.testing.assert_allclose(robot.body.targets, rest_pose(ROBOT), atol=1e-6)  # lying


def test_a_simulated_robot_has_no_servos_to_calibrate(tmp_path):
    running = RunningRobot(tmp_path)
    try:
        with connect(running.port) as client:
            assert client.info["servo_calibration"] is False
            error = refused(lambda: client.calibrate_servos("start"), "not_supported")
            assert "--backend pupper|dynamixel" in error.message
            client.set_command(0.1, 0.0, 0.0)  # the robot walks on
    finally:
        running.close()
