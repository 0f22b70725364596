"""A worked example: plug a real robot into quadgait by writing one `Backend`.

This robot has twelve position servos on one serial bus: each takes a goal position in ticks
(0…4095 over 300°, as many bus servos do) and reports its present position in ticks. Each joint
is mounted with its own sign and zero: `Calibration` maps the robot file's radians (its joint
order and axes) to the bus's ticks and back. `LoopbackBus` stands in for the serial port so
that this example runs (and is tested) without hardware: it moves each servo toward its goal
at a fixed speed. For a real robot, write a bus class with the same two methods.

Run it: `python docs/examples/servo_bus_backend.py` walks the ERS-210's trot for one second
on the loopback bus and prints how far the servos lag their targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadgait import gait, robots
from quadgait.backend import Backend, BodyState
from quadgait.command import Command
from quadgait.link.robot import Controller

TICKS = 4096
TICKS_PER_RAD = TICKS / math.radians(300.0)
CENTRE = TICKS // 2


@dataclass(frozen=True)
class Calibration:
    """Per joint (12, the robot file's order): +1 or −1 where the servo turns against the
    robot file's axis, and the servo's reading (rad) when the joint is at the file's zero."""

    sign: np.ndarray
    zero: np.ndarray

    def to_ticks(self, angles: np.ndarray) -> np.ndarray:
        servo = self.sign * np.asarray(angles) + self.zero
        return np.clip(np.rint(CENTRE + servo * TICKS_PER_RAD), 0, TICKS - 1).astype(int)

    def to_radians(self, ticks: np.ndarray) -> np.ndarray:
        servo = (np.asarray(ticks, dtype=float) - CENTRE) / TICKS_PER_RAD
        return self.sign * (servo - self.zero)


class LoopbackBus:
    """A pretend servo bus: each servo moves toward its goal by at most `step` ticks a call."""

    def __init__(self, step: int = 40) -> None:
        self.goal = np.full(12, CENTRE)
        self.present = np.full(12, CENTRE)
        self.step = step
        self.writes = 0

    def write_positions(self, ticks: np.ndarray) -> None:
        self.goal = np.asarray(ticks, dtype=int).copy()
        self.writes += 1

    def read_positions(self) -> np.ndarray:
        self.present = self.present + np.clip(self.goal - self.present, -self.step, self.step)
        return self.present.copy()


class ServoBusBackend(Backend):
    """Twelve bus servos as the control loop's robot body: targets out, positions back."""

    def __init__(self, bus, calibration: Calibration) -> None:
        self.bus = bus
        self.calibration = calibration

    def start(self, targets: np.ndarray) -> None:
        # A real robot should be lifted or lying down here: the servos jump to the first pose.
        self.bus.write_positions(self.calibration.to_ticks(targets))

    def write(self, targets: np.ndarray) -> None:
        # One bus transaction a frame: the loop calls write, advance and read every 8 ms, so
        # all three together must stay well under the frame (the loop counts overruns).
        self.bus.write_positions(self.calibration.to_ticks(targets))

    def read(self) -> BodyState:
        # No torso pose without motion capture: the link then reports no measured speed.
        joints = self.calibration.to_radians(self.bus.read_positions())
        return BodyState(joints=joints)


def mirrored_calibration() -> Calibration:
    """The right legs' abductor and knee servos mounted mirrored (turning against the file's
    axes), every servo with a small zero offset, as a hand calibration might find them."""
    sign = np.tile([1.0, 1.0, 1.0, 1.0, -1.0, -1.0], 2)  # fl fr rl rr × rotator abductor knee
    zero = np.radians(np.linspace(-3.0, 3.0, 12))
    return Calibration(sign, zero)


def main() -> None:
    robot = robots.load("ers210")
    bus = LoopbackBus()
    controller = Controller(
        robot, gait.preset("trot"), ServoBusBackend(bus, mirrored_calibration()), realtime=False
    )
    controller.command = Command(vx=0.05)
    for _ in range(round(1.0 / robot.motion_frame)):
        controller.step_frame()
    lag = np.abs(controller.engine.targets - controller.state.joints).max()
    print(f"{bus.writes} bus writes; largest lag of a servo behind its target {lag:.3f} rad")


if __name__ == "__main__":
    main()
