"""Speed figures of the shipped gaits on the simulated robots, each measured with `--robust`.

Run:  .venv/bin/python bench/bench_speed.py [--seconds 8] [--sensitivity GAIT]

Each figure is what `quadgait walk --robot R --gait G --max DIR --seconds 8 --robust --json`
measures on the simulated torso: the worst of physics steps 2 and 1 ms × floor frictions 0.8
and 1.0, after 1 s of settling, with joint speeds, joint torques and swing contacts sampled at
every physics step. Beside it: the paper's figure, the swing contact, the worst joint speed
against its no-load speed, and the physical limit (`quadgait.speed_limit.physical_limit`: the
best over postures of what the servos' loaded torque–speed curve allows stance and swing).
Then the sensitivity of the fast gait's forward speed to the servo estimates (no-load speed
3 / 4 / 5 rad/s, stall torque −40% / +40%) and to the contact model's softness. Prints
markdown for docs/performance.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import feasibility, robots
from quadgait import gait as gait_module
from quadgait.gait_arrays import GaitArrays
from quadgait.sim.model import Variation
from quadgait.sim.run import walk_robust
from quadgait.speed_limit import physical_limit
from quadgait.tune.objective import PAPER_FIGURES, speed_along

DIRECTIONS = ("forward", "backward", "sideways", "turn")
HEADER = (
    "| run | command | measured (worst of 4) | paper | swing contact | fell | roll / pitch max "
    "| joint speed p99 / no-load | past no-load | physical limit | measured / limit |\n"
    "| --- | ---: | ---: | ---: | ---: | --- | --- | ---: | ---: | ---: | ---: |"
)


def measure(robot, gait, direction, seconds, variation=None):
    """`quadgait walk --max DIRECTION --robust` in code: (command, worst result, speed)."""
    arrays = GaitArrays.of(robot, [gait])
    limits = feasibility.step_limits(robot, arrays)
    command = feasibility.largest_command(arrays, limits, direction)[0]
    worst, _ = walk_robust(robot, gait, command, seconds, 1.0, variation)
    return command, worst, speed_along(worst, direction)


def row(label, robot, command, worst, speed, direction, limit):
    unit = "rad/s" if direction == "turn" else "m/s"
    no_load = np.array([j.no_load_speed for leg in robot.legs.values() for j in leg.joints])
    share = float(np.max(np.array(worst.joint_speed_p99) / no_load))
    paper = f"{PAPER_FIGURES[direction]:g}" if robot.name == "ers210" else "—"
    return (
        f"| {label} | {np.abs(command).max():.3f} | **{speed:.3f} {unit}** | {paper} "
        f"| {worst.swing_contact:.1%} | {'yes' if worst.fell else 'no'} "
        f"| {np.degrees(worst.roll_max):.1f}° / {np.degrees(worst.pitch_max):.1f}° "
        f"| {share:.2f} | {worst.over_no_load_speed:.2%} | {limit:.3f} | {speed / limit:.2f} |"
    )


def table(robot, gait_name, seconds, limits):
    gait = gait_module.resolve(gait_name, robot)
    print(
        f"\n#### {gait.name} on {robot.title} "
        f"(`quadgait walk --robot {robot.name} --gait {gait_name} --max DIR --seconds "
        f"{seconds:g} --robust`)\n"
    )
    print(HEADER)
    for direction in DIRECTIONS:
        command, worst, speed = measure(robot, gait, direction, seconds)
        print(row(direction, robot, command, worst, speed, direction, limits[direction]))
        sys.stdout.flush()


def sensitivity(robot, gait_name, seconds, limit):
    gait = gait_module.resolve(gait_name, robot)
    print(f"\n#### {gait.name}: forward speed against the servo and contact estimates\n")
    title, rule = HEADER.splitlines()
    print(f"{title} paw sinking |\n{rule} ---: |")
    base = Variation()
    for label, variation in (
        ("as estimated (4 rad/s, 0.5 N·m)", base),
        ("no-load speed 3 rad/s", dataclasses.replace(base, no_load_speed_scale=0.75)),
        ("no-load speed 5 rad/s", dataclasses.replace(base, no_load_speed_scale=1.25)),
        ("stall torque −40% (0.3 N·m)", dataclasses.replace(base, strength=0.6)),
        ("stall torque +40% (0.7 N·m)", dataclasses.replace(base, strength=1.4)),
        ("stiffer contact (time constant 0.01 s)", dataclasses.replace(base, floor_softness=0.01)),
        ("softer contact (0.04 s)", dataclasses.replace(base, floor_softness=0.04)),
        ("much softer contact (0.08 s)", dataclasses.replace(base, floor_softness=0.08)),
    ):
        command, worst, speed = measure(robot, gait, "forward", seconds, variation)
        print(
            row(label, robot, command, worst, speed, "forward", limit)
            + f" {worst.sinking * 1000:.1f} mm |"
        )
        sys.stdout.flush()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument(
        "--gaits",
        nargs="*",
        default=["ers210:ers210-fast", "ers210:ers210-trot", "go1:go1-fast", "go1:go1-trot"],
        help="ROBOT:GAIT pairs (default: the shipped tuned gaits and their starts)",
    )
    parser.add_argument("--sensitivity", default="ers210:ers210-fast", help="ROBOT:GAIT or ''")
    arguments = parser.parse_args()
    started = time.perf_counter()
    machine = platform.processor() or platform.machine()
    print(
        f"<!-- bench/bench_speed.py --seconds {arguments.seconds:g}, {datetime.date.today()}, "
        f"{machine} -->"
    )
    limits: dict[str, dict[str, float]] = {}
    for pair in arguments.gaits:
        robot_name, gait_name = pair.split(":")
        robot = robots.load(robot_name)
        if robot_name not in limits:
            limits[robot_name] = {d: physical_limit(robot, d).speed for d in DIRECTIONS}
        try:
            table(robot, gait_name, arguments.seconds, limits[robot_name])
        except gait_module.GaitError as error:
            print(f"\n{gait_name} on {robot_name}: refused ({error})")
    if arguments.sensitivity:
        robot_name, gait_name = arguments.sensitivity.split(":")
        robot = robots.load(robot_name)
        limit = limits.get(robot_name, {}).get("forward") or physical_limit(robot).speed
        sensitivity(robot, gait_name, arguments.seconds, limit)
    print(f"\n(bench took {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
