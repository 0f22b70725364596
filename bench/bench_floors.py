"""Does a gait's speed hold on floors it was not tuned on? Each direction on several floor sets.

Run:  .venv/bin/python bench/bench_floors.py [--robot ers210] [--gait ers210-trot ...]
                                              [--seeds 0,1,2,3,4] [--seconds 8]

`quadgait walk --max DIR --robust --seed S` walks the robust set of conditions
(`quadgait.sim.conditions`) on uneven floors drawn from S; the figures in `gait list` and
docs/performance.md are seed 0's. A search sees one set of floors (or one per robot,
`quadgait.sim.conditions.floor_seed`), so a gait may fit the bumps and ridges it was tuned on.
This walks each gait's largest command in each direction on the floors of every seed given, the
nominal robot, and prints each seed's worst speed of the set and the worst over all seeds, with
the least share of the command, as a markdown table for docs/performance.md.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import feasibility, robots
from quadgait import gait as gait_module
from quadgait.gait_arrays import GaitArrays
from quadgait.sim.run import walk_robust
from quadgait.tune.objective import progress, speed_along

DIRECTIONS = ("forward", "backward", "sideways", "turn")
AXIS = {"forward": 0, "backward": 0, "sideways": 1, "turn": 2}


def seeds(text: str) -> list[int]:
    try:
        found = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--seeds wants whole numbers, e.g. 0,1,2: {text!r}"
        ) from None
    if not found:
        raise argparse.ArgumentTypeError("--seeds wants at least one seed")
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ers210", help="robot (ers210)")
    parser.add_argument(
        "--gait", action="append", help="gait names or files (default: the robot's shipped ones)"
    )
    parser.add_argument("--seeds", type=seeds, default=[0, 1, 2, 3, 4], help="floor seeds (0-4)")
    parser.add_argument("--seconds", type=float, default=8.0, help="simulated seconds a run (8)")
    parser.add_argument(
        "--direction", action="append", choices=DIRECTIONS, help="directions (default: all four)"
    )
    arguments = parser.parse_args()
    robot = robots.load(arguments.robot)
    names = arguments.gait or [
        path.stem for path in gait_module.gait_files() if path.stem.startswith(f"{robot.name}-")
    ]
    started = time.perf_counter()
    shown = ",".join(map(str, arguments.seeds))
    print(
        f"bench_floors: {datetime.date.today()}, {platform.node()}, "
        f"{platform.processor() or '?'}; `python bench/bench_floors.py --robot {robot.name} "
        f"--seeds {shown} --seconds {arguments.seconds:g}`\n"
    )
    heads = " | ".join(f"seed {seed}" for seed in arguments.seeds)
    print(f"| gait | direction | command | {heads} | worst | share |")
    print("| --- | --- | ---: |" + " ---: |" * (len(arguments.seeds) + 2))
    for name in names:
        gait = gait_module.resolve(name, robot)
        label = Path(name).stem if str(name).endswith((".yaml", ".yml")) else name
        arrays = GaitArrays.of(robot, [gait])
        limits = feasibility.step_limits(robot, arrays)
        for direction in arguments.direction or DIRECTIONS:
            command = feasibility.largest_command(arrays, limits, direction)[0]
            wanted = abs(float(command[AXIS[direction]]))
            if wanted == 0:
                continue
            speeds = []
            for seed in arguments.seeds:
                _, every = walk_robust(robot, gait, command, arguments.seconds, seed=seed)
                # the worst run's speed, a fallen run's at most 0
                speeds.append(min(progress(r, direction, speed_along(r, direction)) for r in every))
            scale, unit = (1.0, "rad/s") if direction == "turn" else (1000.0, "mm/s")
            cells = " | ".join(f"{speed * scale:.0f}" if scale > 1 else f"{speed:.2f}"
                               for speed in speeds)  # fmt: skip
            least = min(speeds)
            figure = f"{least * scale:.0f}" if scale > 1 else f"{least:.2f}"
            asked = f"{wanted * scale:.0f}" if scale > 1 else f"{wanted:.2f}"
            print(
                f"| {label} | {direction} | {asked} {unit} | {cells} | **{figure}** "
                f"| {least / wanted:.0%} |",
                flush=True,
            )
    print(f"\n({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
