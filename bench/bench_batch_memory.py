"""Benchmark: the memory and set-up time of one tuner batch's simulated robots.

Run:  .venv/bin/python bench/bench_batch_memory.py [--trials 2] [--robots 3]

A search's batch walks each of its trials in each direction of the objective on the same robots
and floors (`quadgait.tune.objective.Conditions.robust`: the robust physics conditions for the
nominal robot and `--robots − 1` varied ones, each on uneven floors of its own). Built two ways,
each in a fresh process so that its peak resident memory is its own:

* shared: `quadgait.sim.body.SimulatedBodies`, as the tuner builds it (robots alike share one
  compiled model);
* one model a run: a compiled model for every run, as `SimulatedBodies` did until 2026-12-24.

Printed: runs, distinct models, peak resident memory (MB) and seconds to build. Figures are
printed, never asserted by the tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

DIRECTIONS = ("forward", "backward", "sideways", "turn")


def build(mode: str, trials: int, robots_: int) -> dict:
    """Build one batch's robots `mode`-wise in this process; what it cost."""
    import numpy as np

    from quadgait import feasibility, gait, robots
    from quadgait.gait_arrays import GaitArrays
    from quadgait.sim.body import SimulatedBodies
    from quadgait.sim.floor import Floor
    from quadgait.sim.model import compile_model
    from quadgait.sim.run import _laid
    from quadgait.tune.objective import Conditions

    robot = robots.load("ers210")
    start = gait.resolve("ers210-trot", robot)
    arrays = GaitArrays.of(robot, [start])
    limits = feasibility.step_limits(robot, arrays)
    conditions = Conditions.robust(robot, robots_, seed=0)
    variations = []
    for _ in range(trials):
        for direction in DIRECTIONS:
            command = np.asarray(feasibility.largest_command(arrays, limits, direction)[0])
            variations += [_laid(v, command, conditions.seconds) for v in conditions.variations]
    began = time.perf_counter()
    if mode == "shared":
        models = SimulatedBodies(robot, variations).models
    else:
        geoms = max((v.floor or Floor()).geoms for v in variations)
        models = [compile_model(robot, variation, geoms) for variation in variations]
    seconds = time.perf_counter() - began
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KB on Linux
    return {
        "mode": mode,
        "runs": len(variations),
        "models": len({id(model) for model in models}),
        "peak_mb": round(peak),
        "seconds": round(seconds, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2, help="trials in the batch (2)")
    parser.add_argument("--robots", type=int, default=3, help="robots a trial (3)")
    parser.add_argument("--mode", choices=("shared", "apart"), help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.mode:  # the child: one build, its figures on stdout
        print(json.dumps(build(arguments.mode, arguments.trials, arguments.robots)))
        return
    print(f"{datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC, {platform.node()}, "
          f"{platform.machine()}; {arguments.trials} trials × {len(DIRECTIONS)} directions × "
          f"the robust set for {arguments.robots} robots")  # fmt: skip
    print("| build | runs | models | peak memory | seconds |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for mode in ("shared", "apart"):
        child = subprocess.run(
            [sys.executable, __file__, "--mode", mode, "--trials", str(arguments.trials),
             "--robots", str(arguments.robots)],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        row = json.loads(child.stdout)
        label = "shared (SimulatedBodies)" if mode == "shared" else "one model a run"
        print(f"| {label} | {row['runs']} | {row['models']} | {row['peak_mb']} MB "
              f"| {row['seconds']} |")  # fmt: skip


if __name__ == "__main__":
    main()
