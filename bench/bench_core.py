"""Benchmark of the gait core: one motion frame, a batched frame, batched inverse kinematics.

Run:  .venv/bin/python bench/bench_core.py   (or `make bench`)

Prints each figure with its target; nothing here is asserted by the test suite. Also times the
same machine's cost of one tiny NumPy multiply, so figures from noisy machines can be compared
as ratios.
"""

from __future__ import annotations

import datetime
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import gait, kinematics, robots
from quadgait.command import Command
from quadgait.engine import BatchEngine, Engine


def paired_times(function, reference, repeats: int, inner: int) -> tuple[float, float]:
    """Median times (s) of `function` and of `reference`, measured in alternating blocks.

    This machine's speed drifts by 2× over minutes; alternating keeps the ratio honest.
    """
    ours, theirs = [], []
    for _ in range(repeats):
        for timer, samples in ((function, ours), (reference, theirs)):
            start = time.perf_counter()
            for _ in range(inner):
                timer()
            samples.append((time.perf_counter() - start) / inner)
    return statistics.median(ours), statistics.median(theirs)


def median_time(function, repeats: int, inner: int) -> float:
    """Median over `repeats` of the mean time of `inner` calls, in seconds."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            function()
        samples.append((time.perf_counter() - start) / inner)
    return statistics.median(samples)


def main() -> None:
    robot = robots.load("ers210")
    trot = gait.preset("trot")
    results: dict[str, float] = {}

    tiny_a, tiny_b = np.random.rand(1, 4), np.random.rand(1, 4)

    def multiply() -> None:
        tiny_a * tiny_b

    engine = Engine(robot, trot)
    command = Command(0.1, 0.02, 0.3)
    for _ in range(200):
        engine.step(command)
    frame, unit = paired_times(lambda: engine.step(command), multiply, 100, 200)
    results["frame_us"] = frame * 1e6
    results["numpy_multiply_us"] = unit * 1e6

    # A command that changes every frame (a joystick), beyond the step limits so that it is
    # scaled, against the same engine keeping one command: alternating blocks, one ratio.
    rng = np.random.default_rng(1)
    joystick = [
        Command(*values) for values in rng.uniform([-0.3, -0.2, -1.5], [0.3, 0.2, 1.5], (400, 3))
    ]
    iterator = iter(joystick * 10_000)
    changing, fixed = paired_times(
        lambda: engine.step(next(iterator)), lambda: engine.step(command), 100, 200
    )
    results["frame_new_command_us"] = changing * 1e6
    results["frame_fixed_command_us"] = fixed * 1e6
    results["new_over_fixed"] = changing / fixed

    batch = BatchEngine(robot, [trot] * 1024)
    batch_commands = np.tile([0.1, 0.02, 0.3], (1024, 1))
    for _ in range(20):
        batch.step(batch_commands)
    results["batch_1024_frame_ms"] = median_time(lambda: batch.step(batch_commands), 30, 10) * 1e3
    sweeps = rng.uniform([-0.3, -0.2, -1.5], [0.3, 0.2, 1.5], (16, 1024, 3))
    counter = iter(range(10**9))
    results["batch_1024_new_commands_ms"] = (
        median_time(lambda: batch.step(sweeps[next(counter) % 16]), 30, 10) * 1e3
    )

    legs = kinematics.LegSet.of(list(robot.legs.values()))
    rng = np.random.default_rng(0)
    angles = rng.uniform(legs.lower, legs.upper, size=(250_000, 4, 3))
    angles[..., 2] = np.abs(angles[..., 2])
    paws = kinematics.forward(legs, angles)
    seconds = median_time(lambda: kinematics.solve(legs, paws), 7, 1)
    results["ik_million_per_s"] = paws.shape[0] * 4 / seconds / 1e6

    targets = {
        "frame_us": ("<=", 30.0),
        "frame_new_command_us": ("<=", 30.0),
        "new_over_fixed": ("<=", 1.3),
        "batch_1024_frame_ms": ("<=", 2.0),
        "batch_1024_new_commands_ms": ("<=", 2.0),
        "ik_million_per_s": (">=", 5.0),
    }
    machine = platform.processor() or platform.machine()
    print(f"quadgait gait-core benchmark, {datetime.date.today()}, {machine}")
    print(f"python {platform.python_version()}, numpy {np.__version__}")
    for key, value in results.items():
        target = targets.get(key)
        verdict = ""
        if target:
            sign, bound = target
            ok = value <= bound if sign == "<=" else value >= bound
            verdict = f"   target {sign} {bound:g}: {'met' if ok else 'NOT met'}"
        print(f"{key:24s} {value:10.3f}{verdict}")
    units = results["frame_us"] / results["numpy_multiply_us"]
    print(f"frame / numpy multiply   {units:10.1f}  (the frame in tiny-NumPy-call units)")
    print(json.dumps({k: round(v, 4) for k, v in results.items()}))


if __name__ == "__main__":
    main()
