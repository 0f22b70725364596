"""Does each shipped gait walk, as the physics says? The record behind `quadgait gait list`.

Run:  .venv/bin/python bench/bench_gaits.py [--robot ers210] [--seconds 8] [--gait NAME ...]
                                             [--direction turn ...] [--stand 60]

For every shipped gait a robot can take (`feasibility.walkable`) and each direction it has a
step in, walks the largest command under the robust set of conditions
(`quadgait.sim.conditions`: `quadgait walk --max DIR --robust`) and keeps the worst: the speed,
whether every run stayed upright, the swing contact and swing load; and, at a zero command for
`--stand` seconds (60) under the same conditions, how far the body moved (the engine rests the
legs: under 5 mm is standing still, `gait_record.STILL`). Writes
src/quadgait/gaits/measured.json (`quadgait.gait_record`) and prints a markdown table for
docs/performance.md.
"""

from __future__ import annotations

import argparse
import datetime
import math
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import feasibility, gait_record, robots
from quadgait import gait as gait_module
from quadgait.gait_arrays import GaitArrays
from quadgait.sim.run import walk_robust
from quadgait.tune.objective import speed_along

DIRECTIONS = ("forward", "backward", "sideways", "turn")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", action="append", help="robots (default: all)")
    parser.add_argument("--gait", action="append", help="gaits (default: every shipped one)")
    parser.add_argument("--seconds", type=float, default=8.0, help="simulated seconds a run (8)")
    parser.add_argument(
        "--stand", type=float, default=60.0, help="seconds at a zero command (60; 0: skip)"
    )
    parser.add_argument(
        "--direction",
        action="append",
        choices=DIRECTIONS,
        help="directions to walk again (default: all), for the gaits the record has; it "
        "keeps their other figures",
    )
    arguments = parser.parse_args()
    record = gait_record.load()
    started = time.perf_counter()
    print(
        f"bench_gaits: {datetime.date.today()}, {platform.node()}, {platform.processor() or '?'};"
        f" `python bench/bench_gaits.py {' '.join(sys.argv[1:])}`\n"
    )
    print("| robot | gait | direction | command | worst speed | share | upright "
          "| swing contact | swing load |\n| --- | --- | --- | ---: | ---: | ---: | --- | ---: "
          "| ---: |")  # fmt: skip
    for name in arguments.robot or robots.available():
        robot = robots.load(name)
        entry = record.setdefault(name, {})
        if entry.get("figures") != gait_record.servo_figures(robot):
            entry["gaits"] = {}  # made on other servo figures: stale, start again
        entry.update(
            date=str(datetime.date.today()),
            command=f"quadgait walk --robot {name} --gait G --max DIR "
            f"--seconds {arguments.seconds:g} --robust",
            figures=gait_record.servo_figures(robot),
        )
        gaits = entry.setdefault("gaits", {})
        for path in gait_module.gait_files():
            if arguments.gait and path.stem not in arguments.gait:
                continue
            if arguments.direction and path.stem not in gaits:
                continue  # a part of a record would read as the whole
            gait = gait_module.load(path)
            if not feasibility.walkable(robot, gait).ok:
                continue
            arrays = GaitArrays.of(robot, [gait])
            limits = feasibility.step_limits(robot, arrays)
            measured = {}
            for direction in arguments.direction or DIRECTIONS:
                command = feasibility.largest_command(arrays, limits, direction)[0]
                axis = 2 if direction == "turn" else (1 if direction == "sideways" else 0)
                wanted = abs(float(command[axis]))
                if wanted == 0:
                    continue
                worst, every = walk_robust(robot, gait, command, arguments.seconds, 1.0)
                speed = speed_along(worst, direction)
                upright = not any(r.fell for r in every) and all(
                    max(r.roll_max, r.pitch_max) <= math.radians(15) for r in every
                )
                measured[direction] = {
                    "command": round(wanted, 5),
                    "speed": round(speed, 5),
                    "upright": upright,
                    "swing_contact": worst.swing_contact,
                    "swing_load": worst.swing_load,
                    "date": str(datetime.date.today()),  # a --direction run keeps older ones
                }
                unit = "rad/s" if direction == "turn" else "m/s"
                print(
                    f"| {name} | {path.stem} | {direction} | {wanted:.3f} {unit} | {speed:.3f} "
                    f"| {speed / wanted:.0%} | {'yes' if upright else 'no'} "
                    f"| {worst.swing_contact:.1%} | {worst.swing_load:.1%} |",
                    flush=True,
                )
            if arguments.stand > 0:
                _, every = walk_robust(robot, gait, (0.0, 0.0, 0.0), arguments.stand + 1.0, 1.0)
                moved = max(r.distance for r in every)
                upright = not any(r.fell for r in every)
                measured["stand"] = {
                    "seconds": arguments.stand,
                    "moved": round(moved, 6),
                    "upright": upright,
                }
                print(
                    f"| {name} | {path.stem} | zero command, {arguments.stand:g} s | 0 "
                    f"| moved {moved * 1e3:.2f} mm | | {'yes' if upright else 'no'} | | |",
                    flush=True,
                )
            gaits[path.stem] = {**gaits.get(path.stem, {}), **measured}
            gait_record.save(record)  # after each gait: a stopped run keeps what it measured
    print(f"\n{time.perf_counter() - started:.0f} s; wrote {gait_record.PATH}")


if __name__ == "__main__":
    main()
