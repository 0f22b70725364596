"""Benchmark of the simulated robot: simulated seconds per wall-clock second.

Run:  .venv/bin/python bench/bench_sim.py

* raw physics: `mujoco.batch.Batch` stepping N ERS-210 models with fixed servo targets;
* batch with the engine: the same, with the batched motion engine computing every robot's
  frame each 8 ms (the real path of `quadgait.sim.run.walk_batch`);
* one robot: a plain `mujoco.MjData` with `Engine.step` in the loop.

Each on 1 and 2 threads. Targets (issue 3): the engine costs under 20% of the batch's time
(batch with engine ≥ 80% of raw physics), and the second thread adds ≥ 1.7×. Figures are
printed, never asserted by the tests; raw and engine runs alternate so their ratio is fair.
"""

from __future__ import annotations

import datetime
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import mujoco
import mujoco.batch
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import gait, robots
from quadgait.engine import BatchEngine, Engine
from quadgait.sim.body import SimulatedBodies
from quadgait.sim.model import Variation, compile_model

SIMS = 64
FRAMES = 125  # one simulated second per block
REPEATS = 5


def make_batch(robot, threads: int):
    engine = new_engine(robot)
    bodies = SimulatedBodies(robot, [Variation()] * SIMS, threads=threads)
    bodies.stand(engine.targets)
    return bodies.batch, bodies.batch.state.copy()


def new_engine(robot) -> BatchEngine:
    return BatchEngine(robot, [gait.preset("trot")] * SIMS)


def raw_block(batch, start_state, targets) -> float:
    """Physics alone, replaying the engine's targets computed beforehand."""
    batch.state[:] = start_state
    ctrl = batch.bind("ctrl")
    start = time.perf_counter()
    for frame_targets in targets:
        ctrl[:] = frame_targets
        batch.step(nstep=4)
    return time.perf_counter() - start


def engine_block(batch, start_state, robot, commands) -> float:
    """The same physics with the batched engine computing each frame's targets."""
    batch.state[:] = start_state
    engine = new_engine(robot)
    ctrl = batch.bind("ctrl")
    start = time.perf_counter()
    for _ in range(FRAMES):
        ctrl[:] = engine.step(commands)
        batch.step(nstep=4)
    return time.perf_counter() - start


def single_block(robot) -> float:
    model = compile_model(robot)
    data = mujoco.MjData(model)
    engine = Engine(robot, gait.preset("trot"))
    data.qpos[:7] = [0, 0, 0.12, 1, 0, 0, 0]
    data.qpos[7:] = engine.targets
    command = np.array([0.1, 0.0, 0.0])
    start = time.perf_counter()
    for _ in range(FRAMES):
        data.ctrl[:] = engine.step(command)
        mujoco.mj_step(model, data, nstep=4)
    return time.perf_counter() - start


def main() -> None:
    robot = robots.load("ers210")
    commands = np.tile([0.1, 0.0, 0.0], (SIMS, 1))
    results = {}
    engine = new_engine(robot)
    targets = np.array([engine.step(commands).copy() for _ in range(FRAMES)])
    for threads in (1, 2):
        batch, start_state = make_batch(robot, threads)
        raw, with_engine = [], []
        for _ in range(REPEATS):
            raw.append(raw_block(batch, start_state, targets))
            with_engine.append(engine_block(batch, start_state, robot, commands))
        simulated = SIMS * FRAMES * engine.frame
        results[f"raw_{threads}thread_sim_s_per_s"] = simulated / statistics.median(raw)
        results[f"engine_{threads}thread_sim_s_per_s"] = simulated / statistics.median(with_engine)
    single = statistics.median(single_block(robot) for _ in range(REPEATS))
    results["single_robot_sim_s_per_s"] = FRAMES * 0.008 / single
    results["engine_share_2thread"] = 1 - (
        results["engine_2thread_sim_s_per_s"] / results["raw_2thread_sim_s_per_s"]
    )
    results["second_thread_gain"] = (
        results["engine_2thread_sim_s_per_s"] / results["engine_1thread_sim_s_per_s"]
    )
    machine = platform.processor() or platform.machine()
    print(f"quadgait simulator benchmark, {datetime.date.today()}, {machine}, {SIMS} robots")
    print(f"python {platform.python_version()}, mujoco {mujoco.__version__}")
    for key, value in results.items():
        print(f"{key:30s} {value:10.3f}")
    print("targets: engine_share_2thread < 0.20; second_thread_gain >= 1.7")
    print(json.dumps({k: round(v, 4) for k, v in results.items()}))


if __name__ == "__main__":
    main()
