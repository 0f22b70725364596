"""Same budget, same seeds: CMA-ES, random search and Kohl & Stone's policy gradient.

Run:  .venv/bin/python bench/compare_tuners.py [--trials 300] [--seed 0] [--out DIR]

Each method fills its own study (`quadgait tune --sampler X`, the same search space, start
gait, robots and seed) up to each checkpoint; at every checkpoint the method's best gait so far
is verified on fresh robots and conditions (`quadgait.tune.report.verify`, shorter runs than
the final verification), so the table and the plot compare verified speed, not the search's
own figure. Prints markdown for docs/performance.md and writes DIR/compare_tuners.png.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from quadgait import gait as gait_module
from quadgait import robots
from quadgait.tune import report, space, study
from quadgait.tune.objective import PAPER_FIGURES

METHODS = ("cmaes", "random", "policy-gradient")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ers210")
    parser.add_argument("--objective", default="forward")
    parser.add_argument("--trials", type=int, default=300)
    parser.add_argument("--checkpoints", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--start", default=None, help="start gait (default: the tuner's)")
    parser.add_argument("--out", default="docs/figures")
    arguments = parser.parse_args()
    robot = robots.load(arguments.robot)
    from quadgait.tune.command import _default_start

    start = gait_module.resolve(arguments.start or _default_start(robot), robot)
    search = space.shipped(robot)
    steps = [
        round(arguments.trials * (k + 1) / arguments.checkpoints)
        for k in range(arguments.checkpoints)
    ]
    folder = Path(tempfile.mkdtemp(prefix="compare-tuners-"))
    machine = platform.processor() or platform.machine()
    print(
        f"<!-- bench/compare_tuners.py --trials {arguments.trials} --seed {arguments.seed}, "
        f"{datetime.date.today()}, {machine}; studies in {folder} -->"
    )
    direction = "forward" if arguments.objective == "omni" else arguments.objective
    curves: dict[str, list[tuple[int, float, float]]] = {}
    for method in METHODS:
        settings = study.Settings(
            robot=robot,
            space=search,
            start=start,
            objective=arguments.objective,
            trials=steps[0],
            output=folder / f"{method}.yaml",
            seed=arguments.seed,
            sampler=method,
        )
        the_study = study.open_study(settings)
        began = time.perf_counter()
        curves[method] = []
        for checkpoint in steps:
            study.work(dataclasses.replace(settings, trials=checkpoint), the_study)
            best = study.best_gait(the_study, f"{method}-best", "")
            verified = report.verify(
                robot, best, arguments.objective, arguments.seed, robots=2, seconds=4.0
            )
            speed = min(one.speed for one in verified.score.directions)
            if not verified.honest:
                speed = 0.0  # dragging paws or a fall on fresh robots: not a result
            search_speed = study.best_trial(the_study).user_attrs.get(f"{direction}_speed", 0.0)
            curves[method].append((checkpoint, speed, search_speed))
            print(
                f"<!-- {method} {checkpoint} trials: search {search_speed:.3f}, verified "
                f"{speed:.3f}, {time.perf_counter() - began:.0f} s -->",
                flush=True,
            )
    print(
        f"\n| method | trials | best verified {direction} speed | search's own figure "
        f"| share of the paper's {PAPER_FIGURES[direction]:g} |"
    )
    print("| --- | ---: | ---: | ---: | ---: |")
    for method, points in curves.items():
        trials, verified, searched = points[-1]
        print(
            f"| {method} | {trials} | {verified:.3f} | {searched:.3f} "
            f"| {verified / PAPER_FIGURES[direction]:.2f} |"
        )
    figure, axes = plt.subplots(figsize=(7, 4), layout="constrained")
    for method, points in curves.items():
        axes.plot([p[0] for p in points], [p[1] for p in points], marker="o", label=method)
    axes.axhline(PAPER_FIGURES[direction], color="grey", linestyle=":", label="paper (2003)")
    axes.set_xlabel("trials")
    axes.set_ylabel(f"best verified {direction} speed, m/s")
    axes.set_title(f"{robot.name}: same budget, seed {arguments.seed}")
    axes.grid(alpha=0.3)
    axes.legend()
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    figure.savefig(out / "compare_tuners.png", dpi=110)
    print(f"\n![best verified speed against trials]({out / 'compare_tuners.png'})")


if __name__ == "__main__":
    main()
