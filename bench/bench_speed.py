"""Speed figures of gaits on the simulated robots, each measured with `--robust`.

Run:  .venv/bin/python bench/bench_speed.py [--gait GAIT] [--seconds 5]

Each figure is what `quadgait walk --gait GAIT --max DIR --robust` measures on the simulated
torso (the worst of physics steps 2 and 1 ms and floor frictions 0.8 and 1.0), next to the
paper's figure and the physical limit of the posture (`walk.stance_speed_limit`). Then: the
gallop preset, the top forward speed with the servo torque at −40% and +40% and with the
no-load speed at −25% and +25%, and the Go1's own trot. Prints markdown for
docs/performance.md.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import gait as gait_module
from quadgait import robots, walk
from quadgait.sim.model import Variation
from quadgait.sim.run import walk_robust

PAPER = {"forward": 0.224, "backward": 0.224, "sideways": 0.200, "turn": 2.2}
AXIS = {"forward": 0, "backward": 0, "sideways": 1, "turn": 2}
UNIT = {"forward": "m/s", "backward": "m/s", "sideways": "m/s", "turn": "rad/s"}


def measure(robot, gait, direction, seconds, variation=None):
    arrays = walk.GaitArrays.of(robot, [gait])
    limits = walk.step_limits(robot, arrays)
    command = walk.largest_command(arrays, limits, direction)[0]
    worst, _ = walk_robust(robot, gait, command, seconds, 1.0, variation)
    axis = AXIS[direction]
    sign = np.sign(command[axis])
    measured = [worst.vx, worst.vy, worst.wz][axis] * sign
    physical = float(walk.stance_speed_limit(robot, arrays, direction)[0])
    return command, measured, physical, worst


def row(label, command, measured, physical, worst, unit, target=None):
    angles = f"{np.degrees(worst.roll_max):.1f}° / {np.degrees(worst.pitch_max):.1f}°"
    target_text = f"{target:g}" if target is not None else "—"
    ratio = measured / physical if physical > 0 else float("nan")
    return (
        f"| {label} | {np.abs(command).max():.3f} | {measured:.3f} {unit} | {target_text} | "
        f"{physical:.3f} | {ratio:.2f} | {'yes' if worst.fell else 'no'} | {angles} | "
        f"{worst.slip * 1000:.0f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = "ers210-trot" if (gait_module.PRESETS_DIR / "ers210-trot.yaml").exists() else "trot"
    parser.add_argument("--gait", default=default)
    parser.add_argument("--seconds", type=float, default=5.0)
    arguments = parser.parse_args()
    started = time.perf_counter()
    ers210, go1 = robots.load("ers210"), robots.load("go1")
    gait = gait_module.resolve(arguments.gait, ers210)
    header = (
        "| run | command | measured (worst of 4) | paper | physical limit | measured / limit |"
        " fell | roll / pitch max | slip mm/s |\n| --- | ---: | ---: | ---: | ---: | ---: | --- |"
        " --- | ---: |"
    )
    machine = platform.processor() or platform.machine()
    print(
        f"<!-- bench/bench_speed.py --gait {arguments.gait} --seconds {arguments.seconds:g}, "
        f"{datetime.date.today()}, {machine} -->"
    )
    print(
        f"\n### {gait.name} on the ERS-210 (`quadgait walk --gait {arguments.gait} --max DIR "
        "--robust`)\n"
    )
    print(header)
    for direction in ("forward", "backward", "sideways", "turn"):
        result = measure(ers210, gait, direction, arguments.seconds)
        print(row(direction, *result, UNIT[direction], PAPER[direction]))
        sys.stdout.flush()

    print("\n### The gallop preset on the ERS-210\n")
    gallop = gait_module.preset("gallop")
    try:
        result = measure(ers210, gallop, "forward", arguments.seconds)
        print(header)
        print(row("gallop forward", *result, "m/s"))
    except gait_module.GaitError as error:
        print(f"Rejected before it moves: {error}")

    print("\n### Top forward speed against the servo estimates (the same gait)\n")
    print(header)
    for label, variation in (
        ("torque −40% (0.3 N·m)", Variation(strength=0.6)),
        ("torque as estimated (0.5 N·m)", Variation()),
        ("torque +40% (0.7 N·m)", Variation(strength=1.4)),
        ("no-load speed −25% (3 rad/s)", Variation(no_load_speed_scale=0.75)),
        ("no-load speed +25% (5 rad/s)", Variation(no_load_speed_scale=1.25)),
    ):
        result = measure(ers210, gait, "forward", arguments.seconds, variation)
        print(row(label, *result, "m/s"))
        sys.stdout.flush()

    print("\n### The Go1 trot (`quadgait walk --robot go1 --gait go1-trot --max DIR --robust`)\n")
    go1_trot = gait_module.resolve("go1-trot", go1)
    print(header)
    for direction in ("forward", "backward", "sideways", "turn"):
        result = measure(go1, go1_trot, direction, arguments.seconds)
        print(row(f"{direction} (--max)", *result, UNIT[direction]))
        sys.stdout.flush()
    # The Go1's joints allow steps far beyond what this open-loop trot keeps its balance at;
    # so also moderate commands, as `quadgait walk --robot go1 --gait go1-trot --vx 1.0 --robust`.
    arrays = walk.GaitArrays.of(go1, [go1_trot])
    for label, command, axis in (
        ("forward 1.0 m/s", (1.0, 0.0, 0.0), 0),
        ("backward 0.5 m/s", (-0.5, 0.0, 0.0), 0),
        ("left 0.3 m/s", (0.0, 0.3, 0.0), 1),
        ("turn left 1.0 rad/s", (0.0, 0.0, 1.0), 2),
    ):
        worst, _ = walk_robust(go1, go1_trot, command, arguments.seconds, 1.0)
        measured = [worst.vx, worst.vy, worst.wz][axis] * np.sign(command[axis])
        unit = "rad/s" if axis == 2 else "m/s"
        name = ("forward", "left", "turn_left")[axis]
        physical = float(walk.stance_speed_limit(go1, arrays, name)[0])
        print(row(label, np.array(command), measured, physical, worst, unit))
        sys.stdout.flush()
    print(f"\n(bench took {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
