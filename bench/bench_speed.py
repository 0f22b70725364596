"""Speed figures of the shipped gaits on the simulated robots, each measured with `--robust`.

Run:  .venv/bin/python bench/bench_speed.py [--seconds 8] [--sensitivity ROBOT:GAIT:DIRS]
          [--servo-corners ROBOT:GAIT:DIRS [--corners-on-every-condition] [--seed S]]

Each figure is what `quadgait walk --robot R --gait G --max DIR --seconds 8 --robust --json`
measures on the simulated torso: the worst over the robust set of conditions
(`quadgait.sim.conditions`: time steps, frictions, uneven floors, servos off the model), after
1 s of settling, with joint speeds, joint torques and swing contacts sampled at every physics
step. Beside it: the paper's figure, the swing contact, the worst joint speed
against its no-load speed, and the physical limit (`quadgait.speed_limit.physical_limit`: the
best over postures of what the servos' loaded torque–speed curve allows stance and swing).
Then, for each `--sensitivity` gait, its speed across the bracket of the servo estimates (the
robot file's stall torque and no-load speed at 0.7 / 1 / 1.4 and 0.75 / 1 / 1.33 of their
values: for the ERS-210 0.7–1.4 N·m and 4.5–8 rad/s, docs/servo.md) and across the contact
model's softness (MuJoCo's contact time constant 0.01 / 0.02, the default / 0.03 / 0.04 s),
each still the worst over the robust set. With `--servo-corners`, its speed with the servo's
gains ±30% or latency ±1 frame, each alone, against the nominal servo on a flat floor (issue 19:
a tuned gait holds within 10% of it). Prints markdown for docs/performance.md.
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
from quadgait.sim.conditions import ROBUST_CONDITIONS, floor_seed
from quadgait.sim.model import Variation
from quadgait.sim.run import walk_batch, walk_robust
from quadgait.speed_limit import physical_limit
from quadgait.tune.objective import PAPER_FIGURES, speed_along

DIRECTIONS = ("forward", "backward", "sideways", "turn")
HEADER = (
    "| run | command | measured (worst of the set) | paper | swing contact | fell "
    "| roll / pitch max | joint speed p99 / no-load | past no-load | physical limit "
    "| measured / limit |\n"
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


BRACKET = ((0.7, 1.0, 1.4), (0.75, 1.0, 4 / 3))
"""The servo bracket's ends and middle, as shares of the robot file's stall torque and no-load
speed (ERS-210: 0.7, 1.0, 1.4 N·m and 4.5, 6, 8 rad/s)."""
SOFTNESS = (0.01, 0.02, 0.03, 0.04)
"""Contact time constants, s (MuJoCo's solref; 0.02 is the default the model uses)."""


def sensitivity(robot, gait_name, directions, seconds, limits):
    gait = gait_module.resolve(gait_name, robot)
    joint = next(iter(robot.legs.values())).joints[0]
    stall, no_load = joint.max_torque, joint.no_load_speed
    print(f"\n#### {gait.name}: speed across the servo bracket and the contact's softness\n")
    title, rule = HEADER.splitlines()
    print(f"{title} paw sinking |\n{rule} ---: |")
    cases = [
        (
            f"stall {stall * strength:.2g} N·m, no-load {no_load * speed:.2g} rad/s",
            Variation(strength=strength, no_load_speed_scale=speed),
        )
        for strength in BRACKET[0]
        for speed in BRACKET[1]
    ]
    cases += [
        (f"contact time constant {softness:g} s", Variation(floor_softness=softness))
        for softness in SOFTNESS
        if softness != 0.02
    ]
    for direction in directions:
        for label, variation in cases:
            command, worst, speed = measure(robot, gait, direction, seconds, variation)
            print(
                row(f"{direction}, {label}", robot, command, worst, speed, direction,
                    limits[direction])
                + f" {worst.sinking * 1000:.1f} mm |",
                flush=True,
            )  # fmt: skip


SERVO_CORNERS = (
    ("kp ×0.7", (0.7, 1.0), 0),
    ("kp ×1.3", (1.3, 1.0), 0),
    ("kd ×0.7", (1.0, 0.7), 0),
    ("kd ×1.3", (1.0, 1.3), 0),
    ("latency −1 frame", (1.0, 1.0), -1),
    ("latency +1 frame", (1.0, 1.0), +1),
)
"""The servo changes a tuned gait must hold within 10% across (issue 19: gains ±30%, latency
±1 frame), each alone: (label, (kp, kd) scales, latency change in frames)."""


def servo_corners(robot, gait_name, directions, seconds, every_condition=False, seed=0):
    """The gait's speed at its largest command with the servo's gains or latency changed, each
    alone, on the robust set's first condition (flat, 2 ms, μ 0.9): against the nominal servo
    there, so that the change is the servo's and not the floor's. With `every_condition`, the
    same on each condition of the robust set (its time step, friction and floor, drawn from
    `seed` as `walk --robust --seed` draws it; the servo nominal but for the corner), and each
    corner's worst over them: so that a gait is not judged on one floor's luck."""
    gait = gait_module.resolve(gait_name, robot)
    arrays = GaitArrays.of(robot, [gait])
    limits = feasibility.step_limits(robot, arrays)
    conditions = list(enumerate(ROBUST_CONDITIONS))[: None if every_condition else 1]
    where = "each condition of the robust set" if every_condition else conditions[0][1].describe()
    print(
        f"\n#### {gait.name}: speed with the servo's gains or latency changed "
        f"({where}, {seconds:g} s)\n"
    )
    print("| direction | condition | servo | command | measured | against nominal | fell |")
    print("| --- | --- | --- | ---: | ---: | ---: | --- |")
    cases = [("nominal", (1.0, 1.0), 0), *SERVO_CORNERS]
    count = len(ROBUST_CONDITIONS)
    variations = [
        dataclasses.replace(condition, gains=gains, latency=latency).variation(
            robot, Variation(), floor_seed(seed, 0, count, number)
        )
        for number, condition in conditions
        for _, gains, latency in cases
    ]
    for direction in directions:
        command = feasibility.largest_command(arrays, limits, direction)[0]
        results, _ = walk_batch(
            robot, [gait] * len(variations), [command] * len(variations), seconds, 1.0, variations
        )
        worst = dict.fromkeys([label for label, _, _ in SERVO_CORNERS], np.inf)
        for index, (_, condition) in enumerate(conditions):
            runs = results[index * len(cases) : (index + 1) * len(cases)]
            nominal = speed_along(runs[0], direction)
            floor = dataclasses.replace(condition, gains=(1.0, 1.0), latency=0).describe()
            for (label, _, _), result in zip(cases, runs, strict=True):
                speed = speed_along(result, direction)
                if label in worst:
                    worst[label] = min(worst[label], speed / nominal - 1)
                print(
                    f"| {direction} | {floor} | {label} "
                    f"| {np.abs(command).max():.3f} | {speed:.3f} | {speed / nominal - 1:+.1%} "
                    f"| {'yes' if result.fell else 'no'} |",
                    flush=True,
                )
        if every_condition:
            print(
                f"| {direction} | **worst over the set** | "
                + ", ".join(f"{label} {change:+.1%}" for label, change in worst.items())
                + " | | | | |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument(
        "--gaits",
        nargs="*",
        default=["ers210:ers210-fast", "ers210:ers210-trot", "go1:go1-fast", "go1:go1-trot"],
        help="ROBOT:GAIT pairs (default: the shipped tuned gaits and their starts)",
    )
    parser.add_argument(
        "--sensitivity",
        nargs="*",
        default=["ers210:ers210-fast:forward", "ers210:ers210-trot:forward,sideways,turn"],
        help="ROBOT:GAIT:DIRECTION,... (none: skip)",
    )
    parser.add_argument(
        "--servo-corners",
        nargs="*",
        default=[],
        help="ROBOT:GAIT:DIRECTION,...: the speed with the servo's gains ±30%% or latency "
        "±1 frame, each alone, against the nominal servo (none by default)",
    )
    parser.add_argument(
        "--corners-on-every-condition",
        action="store_true",
        help="measure the servo corners on each condition of the robust set (its time step, "
        "friction and floor), not only on its flat one, and give each corner's worst",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="the robust set's floors (as walk --robust --seed)"
    )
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
    for triple in arguments.sensitivity:
        robot_name, gait_name, directions = triple.split(":")
        robot = robots.load(robot_name)
        if robot_name not in limits:
            limits[robot_name] = {d: physical_limit(robot, d).speed for d in DIRECTIONS}
        sensitivity(robot, gait_name, directions.split(","), arguments.seconds, limits[robot_name])
    for triple in arguments.servo_corners:
        robot_name, gait_name, directions = triple.split(":")
        servo_corners(
            robots.load(robot_name),
            gait_name,
            directions.split(","),
            arguments.seconds,
            arguments.corners_on_every_condition,
            arguments.seed,
        )
    print(f"\n(bench took {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
