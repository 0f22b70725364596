"""Same budget, same seeds: CMA-ES, random search and Kohl & Stone's policy gradient.

Run:  .venv/bin/python bench/compare_tuners.py [--trials 300] [--seed 0] [--out DIR]

Each method fills its own study (`quadgait tune --sampler X`, the same search space, start
gait, robots and seed) up to each checkpoint; at every checkpoint the method's best gait so far
is walked again on fresh robots and conditions (`quadgait.tune.report.verify`, shorter runs
than the final verification). The table and the plot give both: the best honest speed each
method found on the search's robots, and what its best gait does on fresh ones. Prints
markdown for docs/performance.md and writes DIR/compare_tuners.png.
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
from quadgait.tune import report, results, space, study
from quadgait.tune.objective import PAPER_FIGURES

METHODS = ("cmaes", "random", "policy-gradient")


def honest_best(the_study, direction: str, swing_contact: float) -> float:
    """The best speed among the study's trials that were honest on the search's robots."""
    speeds = [
        results.honest_speed(t, (direction,), swing_contact) for t in results.completed(the_study)
    ]
    return max((speed for speed in speeds if speed is not None), default=0.0)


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
            best = results.best_gait(the_study, f"{method}-best", "")
            verified = report.verify(
                robot, best, arguments.objective, arguments.seed, robots=2, seconds=4.0
            )
            speed = min(one.speed for one in verified.score.directions)
            contact = max(one.swing_contact for one in verified.score.directions)
            search_speed = honest_best(the_study, direction, search.swing_contact)
            curves[method].append((checkpoint, speed, search_speed, verified.honest, contact))
            print(
                f"<!-- {method} {checkpoint} trials: best honest in the search {search_speed:.3f}"
                f", its best verified {speed:.3f} (honest: {verified.honest}, swing contact "
                f"{contact:.1%}), {time.perf_counter() - began:.0f} s -->",
                flush=True,
            )
    print(
        f"\n| method | trials | best honest {direction} speed in the search "
        "| its best gait on fresh robots | honest there | swing contact there |"
    )
    print("| --- | ---: | ---: | ---: | --- | ---: |")
    for method, points in curves.items():
        trials, verified, searched, is_honest, contact = points[-1]
        print(
            f"| {method} | {trials} | {searched:.3f} m/s | {verified:.3f} m/s "
            f"| {'yes' if is_honest else 'no'} | {contact:.1%} |"
        )
    figure, axes = plt.subplots(figsize=(7, 4), layout="constrained")
    for method, points in curves.items():
        (line,) = axes.plot(
            [p[0] for p in points], [p[2] for p in points], marker="o", label=f"{method}: search"
        )
        axes.scatter(
            [p[0] for p in points],
            [p[1] for p in points],
            marker="s",
            facecolors=[line.get_color() if p[3] else "none" for p in points],
            edgecolors=line.get_color(),
            label=f"{method}: fresh robots (filled: honest)",
        )
    axes.axhline(PAPER_FIGURES[direction], color="grey", linestyle=":", label="paper (2003)")
    axes.set_xlabel("trials")
    axes.set_ylabel(f"{direction} speed, m/s")
    axes.set_title(f"{robot.name}: same budget, seed {arguments.seed}")
    axes.grid(alpha=0.3)
    axes.legend()
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    figure.savefig(out / "compare_tuners.png", dpi=110)
    print(f"\n![best verified speed against trials]({out / 'compare_tuners.png'})")


if __name__ == "__main__":
    main()
