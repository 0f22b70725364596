"""`quadgait calibrate-servos`: calibrate a real robot's servos, joint by joint.

    quadgait calibrate-servos --backend pupper --robot pupper --servos my-pupper.yaml
    quadgait calibrate-servos --backend dynamixel --robot pupper --servos bus.yaml --page

Lift the robot so its paws hang free. The legs go to the reference pose; for each joint, nudge
it until the leg matches what the guide describes (or what the page's 3D view shows with
--page), test its direction, and go on. At the end the calibration is written over --servos
(atomically; the old file is kept as SERVOS.yaml.bak) and the robot stands so the paws' heights
can be compared. Ctrl-C stops: the legs lie down and the servos go limp; nothing is written.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from quadgait import gait as gait_module
from quadgait import motion, robots, stopping
from quadgait.hardware import ServoBackend, open_servos
from quadgait.hardware.servo_guide import Guide

STEP = 1.0
"""Degrees a bare + or - nudges."""
HELP = """\
  +  -        nudge the joint 1° positive / negative (+0.2, -5, ... any number of degrees)
  t           test move: the joint turns a little positive and back
  n (Enter)   this joint is done: the next one
  b           back to the previous joint
  q           quit: lie down, go limp, write nothing
  ?           this help"""


def add_parser(commands, robot_option: Callable[[argparse.ArgumentParser], None]) -> None:
    parser = commands.add_parser(
        "calibrate-servos",
        help="calibrate a real robot's servos joint by joint (the robot lifted)",
        description=__doc__.split("\n\n", 2)[2].strip(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--backend", choices=("pupper", "dynamixel"), required=True)
    robot_option(parser)
    parser.add_argument(
        "--servos",
        metavar="SERVOS.yaml",
        required=True,
        help="the calibration file to start from and to write (docs/hardware.md)",
    )
    parser.add_argument(
        "--pigpio", metavar="HOST:PORT", default="localhost:8888", help="pigpiod, for pupper"
    )
    parser.add_argument(
        "--page",
        action="store_true",
        help="guide in the browser instead: the reference pose in 3D, buttons for each step",
    )
    parser.add_argument("--host", default="127.0.0.1", help="the page's address (127.0.0.1)")
    parser.add_argument("--port", type=int, default=8090, help="the page's port (8090)")
    parser.set_defaults(run=run)


def open_guide(arguments: argparse.Namespace) -> Guide:
    robot = robots.load(arguments.robot)
    servos = open_servos(arguments.backend, arguments.servos, robot, pigpio=arguments.pigpio)
    return Guide(robot, ServoBackend(robot, servos), path=arguments.servos)


def run(arguments: argparse.Namespace) -> int:
    guide = open_guide(arguments)  # a broken file fails here, before anything moves
    if arguments.page:
        from quadgait.calibrate_servos.page import serve_page

        return serve_page(guide, arguments.host, arguments.port)
    return guide_in_text(guide)


def guide_in_text(guide: Guide, ask=input, say=print) -> int:
    """The command-line guide: reads a line per step (`ask`), says what to do (`say`)."""
    robot = guide.robot
    say(f"Calibrating {robot.title}'s twelve servos. Lift the robot so its paws hang free.")
    say("The legs now move to the reference pose.")
    saved = False
    try:
        guide.start()
        shown = -1
        while not guide.finished:
            if stopping.requested():
                raise stopping.Stopped
            if shown != guide.step.index:
                pose, turn = guide.expectation()
                say(
                    f"\n[{guide.step.index + 1}/12] {pose}.\n  Nudge it (+ / - degrees) "
                    f"until it is so, then t to test its direction ({turn}). ? for help."
                )
                shown = guide.step.index
            answer = ask(f"{guide.joint}> ").strip()
            if answer in ("", "n"):
                if not guide.step.confirmed:
                    say("  test its direction first (t), or n again to skip the test")
                    if ask(f"{guide.joint}> skip the test? [y/N] ").strip().lower() != "y":
                        continue
                guide.next()
            elif answer == "b":
                guide.back()
                shown = -1
            elif answer == "t":
                guide.test_move()
                _, turn = guide.expectation()
                reply = ask(f"  Did the joint turn as expected ({turn})? [y/n] ").strip().lower()
                guide.confirm(reply.startswith("y"))
                if not reply.startswith("y"):
                    say("  direction reversed; the leg is held where it was. t to test again.")
            elif answer == "?":
                say(HELP)
            elif answer == "q":
                say("quitting: nothing written")
                return stopping.STOPPED
            else:
                try:
                    degrees = _degrees(answer)
                    guide.nudge(degrees)
                except ValueError as error:
                    say(
                        f"  {answer!r}: a nudge is + or - with degrees (+1, -0.2), at most "
                        f"±20° ({error}); ? for help"
                    )
                    continue
                say(
                    f"  {guide.joint} moved {degrees:+g}° ({guide.step.nudged * 57.29578:+.1f}° "
                    "in all)"
                )
        written = guide.save()
        saved = True
        say(f"\nWrote {written} (the old file is {written}.bak).")
        gait = gait_module.resolve(robot.default_gait, robot)
        say("The robot now stands, to compare its paws' heights.")
        say(guide.check(motion.standing_pose(robot, gait)))
        return 0
    finally:
        if not saved:
            say("lying down and going limp")
        guide.close()


def _degrees(answer: str) -> float:
    if answer in ("+", "-"):
        return STEP if answer == "+" else -STEP
    if answer[:1] not in "+-":
        raise ValueError("not a nudge")
    return float(answer)
