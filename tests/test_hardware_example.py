"""docs/hardware.md's worked example: a servo-bus backend drives the real control loop."""

import importlib.util
from pathlib import Path

import numpy as np

from quadgait import gait, robots
from quadgait.command import Command
from quadgait.link.robot import Controller

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "servo_bus_backend.py"
spec = importlib.util.spec_from_file_location("servo_bus_backend", EXAMPLE)
example = importlib.util.module_from_spec(spec)
spec.loader.exec_module(example)

ERS210 = robots.load("ers210")


def test_a_calibration_takes_radians_to_ticks_and_back_within_half_a_tick():
    calibration = example.mirrored_calibration()
    angles = np.random.default_rng(0).uniform(-1.5, 1.5, 12)
    back = calibration.to_radians(calibration.to_ticks(angles))
    assert np.abs(back - angles).max() <= 0.5 / example.TICKS_PER_RAD + 1e-12


def test_the_control_loop_drives_a_servo_bus_robot_with_its_signs_and_zeros():
    bus, calibration = example.LoopbackBus(step=10_000), example.mirrored_calibration()
    controller = Controller(
        ERS210, gait.preset("trot"), example.ServoBusBackend(bus, calibration), realtime=False
    )
    controller.command = Command(vx=0.05)
    for _ in range(50):
        controller.step_frame()
    # What went on the bus is the engine's targets through each joint's sign and zero ...
    sent = calibration.to_radians(bus.goal)
    np.testing.assert_allclose(sent, controller.engine.targets, atol=0.5 / example.TICKS_PER_RAD)
    mirrored = calibration.sign < 0
    raw = (bus.goal - example.CENTRE) / example.TICKS_PER_RAD - calibration.zero
    np.testing.assert_allclose(
        raw[mirrored], -controller.engine.targets[mirrored], atol=0.5 / example.TICKS_PER_RAD
    )
    # ... and what the loop reads back is in the robot file's radians.
    np.testing.assert_allclose(controller.state.joints, sent, atol=1e-12)
    telemetry = controller._snapshot()
    assert telemetry["measured"] is None and telemetry["torso"] is None  # no motion capture
    assert bus.writes == 51  # start, then one transaction a frame


def test_the_worked_example_runs_as_a_script(capsys):
    example.main()
    assert "bus writes" in capsys.readouterr().out
