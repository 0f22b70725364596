"""Benchmark: what the engine's per-joint servo limit does to a paw's path, and to the walk.

Run:  .venv/bin/python bench/bench_rate_limit.py [--gait ers210-trot] [--seeds 0,1,2]

The engine keeps each joint's target within its recommended speed on its own
(`BatchEngine._servo_limits`): a joint that cannot keep up lags while the leg's other joints
go on to their designed angles, so a paw at a limit leaves its designed path. This compares it
with one alternative, written here and nowhere else: each leg's whole joint step scaled down
together until its fastest joint keeps to its limit (the paw moves toward its designed point,
more slowly). For the gait's largest sideways and forward commands:

* the paths, without physics: each paw's mean velocity relative to the body in stance (level
  frame, mm/s; a sideways command asks for none along x), its sideways and forward travel and
  its lift (mm), and the share of frames in which a leg's three joints are all at their limits;
* the walk: `quadgait.sim.run.walk_robust` (8 s, the robust set on floor sets `--seeds`), worst
  speed along the direction, the worst made good (`quadgait.tune.objective.made_good`) and the
  most turned per metre uncommanded.

Figures are printed, never asserted by the tests.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import engine, feasibility, gait, kinematics, robots
from quadgait.gait_arrays import GaitArrays

LIMITS = ("per joint (shipped)", "per leg, scaled")


class LegScaledEngine(engine.BatchEngine):
    """The motion engine with each leg's joint step scaled down together to its limits."""

    def _servo_limits(self, raw: np.ndarray) -> np.ndarray:
        previous = self.targets
        step = np.nan_to_num(raw - previous).reshape(self.size, 4, 3)
        window = self._speed_step.reshape(self.size, 4, 3)
        share = 1.0 / np.maximum(1.0, (np.abs(step) / window).max(axis=-1, keepdims=True))
        return np.clip(previous + (step * share).reshape(self.size, 12), self._lower, self._upper)


def engine_class(limit: str) -> type[engine.BatchEngine]:
    return engine.BatchEngine if limit == LIMITS[0] else LegScaledEngine


def largest(robot, walked, direction: str) -> np.ndarray:
    arrays = GaitArrays.of(robot, [walked])
    return feasibility.largest_command(arrays, feasibility.step_limits(robot, arrays), direction)[0]


def paths(robot, walked, command: np.ndarray, limit: str, seconds: float = 4.0) -> dict:
    """Each paw's path as the limited targets place it, after the first second."""
    batch = engine_class(limit)(robot, [walked])
    legs = list(robot.legs.values())
    posture = batch.gaits.posture
    paws, stance, saturated = [], [], []
    step = (robot.joint_array("max_speed").ravel() * batch.frame).reshape(4, 3)
    for _ in range(round(seconds / batch.frame)):
        before = batch.targets.copy()
        targets = batch.step(command[None])[0]
        in_leg = np.stack(
            [kinematics.forward(leg, targets[3 * i : 3 * i + 3]) for i, leg in enumerate(legs)]
        )
        level = posture.level_frame(in_leg[None])[0]
        paws.append(level)
        stance.append(batch.stance[0].copy())
        moved = np.abs(targets - before[0]).reshape(4, 3)
        saturated.append((moved >= 0.999 * step).all(axis=-1))
    skip = round(1.0 / batch.frame)
    paws, stance = np.array(paws)[skip:], np.array(stance)[skip:].astype(bool)
    velocity = np.diff(paws, axis=0) / batch.frame
    held = stance[1:] & stance[:-1]
    return {
        "stance_velocity": [1000 * velocity[held[:, i], i, :2].mean(axis=0) for i in range(4)],
        "travel": [1000 * np.ptp(paws[:, i, :2], axis=0) for i in range(4)],
        "lift": [1000 * np.ptp(paws[:, i, 2]) for i in range(4)],
        "saturated": float(np.array(saturated)[skip:].mean()),
    }


def walk(args: tuple[str, str, str, int]) -> tuple[str, str, int, float, float, float, bool]:
    """One floor set's robust walk with one limit (in a worker process)."""
    gait_name, limit, direction, seed = args
    from quadgait.sim import run
    from quadgait.tune.objective import made_good, progress, speed_along, turn_per_metre

    run.BatchEngine = engine_class(limit)  # the simulator builds its engine from this name
    robot = robots.load("ers210")
    walked = gait.resolve(gait_name, robot)
    command = largest(robot, walked, direction)
    _, every = run.walk_robust(robot, walked, command, 8.0, 1.0, seed=seed)

    speed = min(progress(r, direction, speed_along(r, direction)) for r in every)
    good = min(progress(r, direction, made_good(r, direction)) for r in every)
    turned = max(turn_per_metre(r, direction) for r in every)
    return limit, direction, seed, speed, good, turned, any(r.fell for r in every)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gait", default="ers210-trot")
    parser.add_argument("--seeds", default="0,1,2", help="floor sets of the robust walks")
    parser.add_argument("--jobs", type=int, default=2)
    options = parser.parse_args()
    seeds = [int(s) for s in options.seeds.split(",")]
    started = time.perf_counter()
    print(
        f"# {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC, {platform.node()}, "
        f"{platform.machine()}, gait {options.gait}"
    )
    robot = robots.load("ers210")
    walked = gait.resolve(options.gait, robot)
    names = list(robot.legs)
    for direction in ("sideways", "forward"):
        command = largest(robot, walked, direction)
        print(
            f"\n## {direction}: command vx {command[0]:.3f} vy {command[1]:.3f} m/s, "
            f"wz {command[2]:.3f} rad/s (paths without physics, after 1 s of 4)\n"
        )
        print("| limit | leg | stance paw velocity x, y (mm/s) | travel x, y (mm) | lift (mm) |")
        print("| --- | --- | --- | --- | ---: |")
        for limit in LIMITS:
            found = paths(robot, walked, command, limit)
            for i, name in enumerate(names):
                vx, vy = found["stance_velocity"][i]
                tx, ty = found["travel"][i]
                print(
                    f"| {limit} | {name} | {vx:.1f}, {vy:.1f} | {tx:.1f}, {ty:.1f} "
                    f"| {found['lift'][i]:.1f} |"
                )
            print(
                f"| {limit} | all | a leg's three joints all at their limits in "
                f"{found['saturated']:.0%} of leg-frames | | |"
            )
    jobs = [
        (options.gait, limit, d, s)
        for limit in LIMITS
        for d in ("sideways", "forward")
        for s in seeds
    ]
    with ProcessPoolExecutor(options.jobs) as pool:
        done = list(pool.map(walk, jobs))
    print(f"\n## walked: worst of the robust set, 8 s, floor sets {options.seeds}\n")
    print(
        "| limit | direction | worst speed, each set | worst | made good, worst | "
        "turned uncommanded, most (°/m) | fell |"
    )
    print("| --- | --- | --- | ---: | ---: | ---: | --- |")
    for limit in LIMITS:
        for direction in ("sideways", "forward"):
            rows = [r for r in done if r[0] == limit and r[1] == direction]
            each = " / ".join(f"{1000 * r[3]:.0f}" for r in rows)
            print(
                f"| {limit} | {direction} | {each} | {1000 * min(r[3] for r in rows):.0f} "
                f"| {1000 * min(r[4] for r in rows):.0f} "
                f"| {np.degrees(max(r[5] for r in rows)):.0f} "
                f"| {'yes' if any(r[6] for r in rows) else 'no'} |"
            )
    print(f"\n(bench took {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
