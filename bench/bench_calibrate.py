"""Odometry calibration figures (issue 12): errors on held-out trials against fitting trials.

Run:  .venv/bin/python bench/bench_calibrate.py [--gaits ers210-trot,ers210-fast]
          [--counts 30,60,120,240] [--variation 5] [--other 6] [--cache DIR]

For each gait, on the robot `--variation` names, what `quadgait calibrate --gait G
--variation V --trials N` finds for each N: the fitting trials are the first N
of one draw (seed 0, 5 s each: the same commands `--trials N` walks), the held-out trials
(`HELD_OUT`) 8 s each, from the held-out seed. Each N's model is chosen by cross-validation
on its fitting trials (`calibrate.fitting.choose`); beside it, the affine map fitted on the
same trials. Then:

* another robot's calibration: the 60-trial calibration of `--variation` on `--other`'s
  held-out trials, against `--other`'s own 60-trial calibration;
* the measure's floor: the held-out composite commands walked for 41 s, and each one's
  long-run velocity taken as the calibration (no model of commands can know more), evaluated
  on the 8 s held-out trials;
* how sharply the body answers: its turn rate as a sideways step is swept (the first gait);
* what limits the model: the cross-validated misfit of the measured wz (rad/s rms) against
  how much one trial's own measurement wanders (the same command, two halves of a 41 s walk);
* parallel walking: 96 trials of 5 s in 2 worker processes against one process with 2
  physics threads (`ROUNDS` alternating rounds).

Prints markdown for docs/performance.md and draws docs/images/calibration.png (the first
gait, 60 trials) and docs/images/calibration-trials.png (errors against N).
"""

from __future__ import annotations

import argparse
import datetime
import os
import pickle
import platform
import resource
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from quadgait import gait as gait_module  # noqa: E402
from quadgait import robots  # noqa: E402
from quadgait.calibrate import fitting, report, trials  # noqa: E402
from quadgait.calibrate.command import SETTLE  # noqa: E402
from quadgait.calibration import Calibration  # noqa: E402
from quadgait.sim.run import walk_batch  # noqa: E402

FITTING_SECONDS, HELD_OUT_SECONDS, LONG_SECONDS = 5.0, 8.0, 41.0
HELD_OUT = {"straight": 20, "sideways": 20, "turning": 20, "composite": 60}
"""Held-out trials a kind: three times more composite ones, the figure the target is set on
(a few turning-heavy trials weigh much in °/m; 20 left it ±30% from one draw to the next)."""
ROUNDS = 5


class Robot:
    """One gait on one robot variation: its trials, walked once (and cached if asked)."""

    def __init__(self, robot, gait, seed, jobs, cache: Path | None, composite_only=False) -> None:
        self.robot, self.gait, self.seed, self.jobs, self.cache = robot, gait, seed, jobs, cache
        self.composite_only = composite_only
        self.body = trials.variation(robot, seed)
        self.scales = trials.axis_scales(robot, gait)

    def _walk(self, name: str, kinds, rng_seed: int, seconds: float) -> list[trials.Trial]:
        path = self.cache / f"{self.gait.name}-{self.seed}-{name}.pkl" if self.cache else None
        if path is not None and path.exists():
            return pickle.loads(path.read_bytes())
        planned = trials.commands(self.robot, self.gait, kinds, np.random.default_rng(rng_seed))
        walked = trials.run(
            self.robot, self.gait, kinds, planned, self.body, seconds, SETTLE, self.jobs
        )
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(pickle.dumps(walked))
        return walked

    def fitting(self, count: int) -> list[trials.Trial]:
        if self.composite_only:
            kinds, name = ["composite"] * count, f"fit{count}c"
        else:
            kinds, name = trials.fitting_kinds(count), f"fit{count}"
        walked = self._walk(name, kinds, 0, FITTING_SECONDS)
        return [trial for trial in walked if not trial.fell]

    def held_out(self) -> list[trials.Trial]:
        kinds = [kind for kind in trials.KINDS for _ in range(HELD_OUT[kind])]
        walked = self._walk("held60", kinds, trials.HELD_OUT_SEED_OFFSET, HELD_OUT_SECONDS)
        return [trial for trial in walked if not trial.fell]

    def long(self, held: list[trials.Trial]) -> list[trials.Trial]:
        """The held-out composite commands, walked for `LONG_SECONDS`."""
        composite = [trial for trial in held if trial.kind == "composite"]
        path = self.cache / f"{self.gait.name}-{self.seed}-long60.pkl" if self.cache else None
        if path is not None and path.exists():
            return pickle.loads(path.read_bytes())
        planned = np.array([trial.commanded for trial in composite])
        walked = trials.run(
            self.robot, self.gait, ["composite"] * len(planned), planned, self.body,
            LONG_SECONDS, SETTLE, self.jobs, batch=8,
        )  # fmt: skip
        if path is not None:
            path.write_bytes(pickle.dumps(walked))
        return walked


class Known:
    """A calibration that knows one trial's long-run velocity (the measure's floor)."""

    def __init__(self, velocity: np.ndarray) -> None:
        self._velocity = velocity

    def velocity(self, command: np.ndarray) -> np.ndarray:
        return self._velocity


def pair(found: trials.Errors) -> str:
    return f"{found.position_error_pct:.1f}% / {found.heading_error_deg_per_m:.1f}°/m"


def by_kind(held, calibration) -> dict[str, trials.Errors]:
    return {kind: report.held_out(held, calibration)[kind]["calibrated"] for kind in trials.KINDS}


def learning(subject: Robot, counts, held) -> list[dict]:
    """Each N: the chosen model and the affine map, on the held-out trials."""
    pool = subject.fitting(max(counts))
    rows = []
    for count in counts:
        fitted = pool[:count]
        started = time.perf_counter()
        choice = fitting.choose(fitted, subject.scales)
        choosing = time.perf_counter() - started
        affine = fitting.Candidate("affine").fit(fitted, subject.scales)
        rows.append(
            {
                "count": count,
                "choice": choice,
                "seconds": choosing,
                "chosen": by_kind(held, choice.calibration),
                "affine": by_kind(held, affine),
            }
        )
    return rows


def print_learning(subject: Robot, rows, held) -> None:
    plain = by_kind(held, Calibration.identity())
    print(f"\n#### {subject.gait.name}, variation {subject.seed}: held-out errors against N\n")
    print(
        "Position error % of distance / heading error °/m; held out: 20 trials of 8 s of each "
        "axis, 60 composite.\n"
    )
    print("| fitting trials | model chosen (cross-validation) | straight | sideways | turning "
          "| composite | composite, affine map |")  # fmt: skip
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: |")
    print(f"| uncalibrated | — | {' | '.join(pair(plain[k]) for k in trials.KINDS)} | — |")
    for row in rows:
        cells = " | ".join(pair(row["chosen"][kind]) for kind in trials.KINDS)
        print(
            f"| {row['count']} | {row['choice'].label} | {cells} | "
            f"{pair(row['affine']['composite'])} |"
        )
    took = ", ".join(f"{row['seconds']:.1f}" for row in rows)
    print(f"\n(cross-validation took {took} s)")


def floor(subject: Robot, held, long) -> tuple[trials.Errors, float]:
    """The long-run oracle on the held-out composite trials, and how far one command's
    measured wz wanders between the two halves of a long walk (rad/s rms)."""
    composite = [trial for trial in held if trial.kind == "composite"]
    known = [Known(trial.measured) for trial in long]
    oracle = trials.errors(composite, known)
    spread = [half(trial, first=True).measured[2] - half(trial, first=False).measured[2]
              for trial in long]  # fmt: skip
    return oracle, float(np.sqrt(np.mean(np.square(spread)) / 2))


def half(trial: trials.Trial, first: bool) -> trials.Trial:
    """The first or last 20 s of a long trial, whole gait periods."""
    periods = int(20.0 / trial.period)
    frames = round(periods * trial.period / trial.frame) + 1
    torso = trial.torso[:frames] if first else trial.torso[-frames:]
    return trials.Trial(
        trial.kind, trial.commanded, trial.applied, torso, trial.frame, trial.period, trial.fell
    )


def misfit(fitted, label_candidate: fitting.Candidate, scales) -> float:
    """Cross-validated rms of the measured wz the candidate misses, rad/s."""
    misses = []
    for fold in range(fitting.FOLDS):
        training = [t for i, t in enumerate(fitted) if i % fitting.FOLDS != fold]
        calibration = label_candidate.fit(training, scales)
        for trial in fitted[fold :: fitting.FOLDS]:
            misses.append(calibration.velocity(trial.applied)[2] - trial.measured[2])
    return float(np.sqrt(np.mean(np.square(misses))))


def candidate_of(label: str) -> fitting.Candidate:
    return next(c for c in fitting.CANDIDATES if c.label == label)


def parallel(robot, gait) -> dict[str, tuple[list[float], list[float]]]:
    """`ROUNDS` alternating runs of 96 trials of 5 s: in 2 worker processes (`trials.run`), in
    one process on 2 physics threads and on 1 (one walk_batch of 96); each way's wall-clock
    and CPU times (this process and its workers), s."""
    body = trials.variation(robot, 5)
    count = 96
    planned = trials.commands(robot, gait, ["composite"] * count, np.random.default_rng(0))
    ways = {
        "2 worker processes": lambda: trials.run(
            robot, gait, ["composite"] * count, planned, body, 5.0, SETTLE, jobs=2
        ),
        "2 physics threads": lambda: walk_batch(
            robot, [gait] * count, planned, 5.0, SETTLE, [body] * count, True, threads=2
        ),
        "1 physics thread": lambda: walk_batch(
            robot, [gait] * count, planned, 5.0, SETTLE, [body] * count, True, threads=1
        ),
    }
    times = {name: ([], []) for name in ways}
    for _ in range(ROUNDS):
        for name, walk in ways.items():
            cpu, wall = _cpu(), time.perf_counter()
            walk()
            times[name][0].append(time.perf_counter() - wall)
            times[name][1].append(_cpu() - cpu)
    return times


def _cpu() -> float:
    own, children = (
        resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
    )
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def print_sweep(subject: Robot) -> None:
    """How sharply the body's turn rate answers a sideways step: vy swept across its range at
    a fixed forward speed and turn rate (0.7 and -0.2 of their axes' largest)."""
    path = (
        subject.cache / f"{subject.gait.name}-{subject.seed}-sweep.pkl" if subject.cache else None
    )
    sideways = np.linspace(-0.65, 0.65, 27) * subject.scales[1]
    planned = np.stack(
        [np.full(27, 0.7 * subject.scales[0]), sideways, np.full(27, -0.2 * subject.scales[2])], 1
    )
    if path is not None and path.exists():
        walked = pickle.loads(path.read_bytes())
    else:
        walked = trials.run(
            subject.robot, subject.gait, ["composite"] * 27, planned, subject.body,
            HELD_OUT_SECONDS, SETTLE, subject.jobs,
        )  # fmt: skip
        if path is not None:
            path.write_bytes(pickle.dumps(walked))
    applied = np.array([trial.applied for trial in walked])
    turn = np.array([trial.measured[2] for trial in walked])
    slope = np.abs(np.diff(turn) / np.diff(applied[:, 1])) * 0.1 * subject.scales[1]
    print(
        f"\nSweep ({subject.gait.name}, variation {subject.seed}): applied vx "
        f"{applied[0, 0]:.3f} m/s, wz {applied[0, 2]:.3f} rad/s, vy from {applied[0, 1]:.3f} to "
        f"{applied[-1, 1]:.3f} m/s: the measured wz runs from {turn.min():.3f} to "
        f"{turn.max():.3f} rad/s, changing by up to {slope.max():.3f} rad/s over a tenth of "
        f"the vy range ({0.1 * subject.scales[1]:.4f} m/s)."
    )


def print_parallel(robot, gait) -> None:
    print(f"\nWalking 96 trials of 5 s, {gait.name} ({ROUNDS} alternating rounds):\n")
    print("| how | wall-clock, least / median | CPU, median |\n| --- | ---: | ---: |")
    for name, (wall, cpu) in parallel(robot, gait).items():
        print(f"| {name} | {min(wall):.1f} / {np.median(wall):.1f} s | {np.median(cpu):.1f} s |")


def print_other(other: Robot, sixty: dict, seed: int) -> None:
    """Variation V's calibration on another robot's held-out trials, and that robot's own."""
    held = other.held_out()
    own = fitting.choose(other.fitting(60), other.scales)
    plain = by_kind(held, Calibration.identity())["composite"]
    borrowed = by_kind(held, sixty["choice"].calibration)["composite"]
    print(
        f"\nAnother robot's calibration ({other.gait.name}, held-out composite of variation "
        f"{other.seed}): uncalibrated {pair(plain)}; variation {seed}'s {sixty['count']}-trial "
        f"calibration {pair(borrowed)}; its own 60-trial one ({own.label}) "
        f"{pair(by_kind(held, own.calibration)['composite'])}."
    )


def print_floor(subject: Robot, held, rows, largest: int) -> trials.Errors:
    """The measure's floor and the model's misfit; the floor."""
    oracle, wander = floor(subject, held, subject.long(held))
    fitted = subject.fitting(largest)
    sixty = next((row for row in rows if row["count"] == 60), rows[0])
    chosen_60 = misfit(fitted[:60], candidate_of(sixty["choice"].label), subject.scales)
    chosen_all = misfit(fitted, candidate_of(rows[-1]["choice"].label), subject.scales)
    affine_60 = misfit(fitted[:60], fitting.CANDIDATES[0], subject.scales)
    print(
        f"\nFloor ({subject.gait.name}): each held-out composite command's own 40 s velocity "
        f"as the calibration: {pair(oracle)}. One command's wz measured over 20 s wanders by "
        f"{wander:.4f} rad/s rms. Cross-validated misfit of the measured wz: affine "
        f"{affine_60:.4f} rad/s at 60 trials; the chosen model {chosen_60:.4f} at 60, "
        f"{chosen_all:.4f} at {rows[-1]['count']}."
    )
    return oracle


def draw_learning(curves: dict[str, list[dict]], floors: dict[str, trials.Errors], path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for index, (key, target, label) in enumerate(
        (
            ("position_error_pct", fitting.TARGET[0], "position error, % of distance"),
            ("heading_error_deg_per_m", fitting.TARGET[1], "heading error, ° per metre"),
        )
    ):
        axis = axes[index]
        for number, (name, rows) in enumerate(curves.items()):
            counts = [row["count"] for row in rows]
            chosen = [getattr(row["chosen"]["composite"], key) for row in rows]
            affine = [getattr(row["affine"]["composite"], key) for row in rows]
            axis.plot(counts, chosen, "o-", color=f"C{number}", label=f"{name}: chosen model")
            axis.plot(counts, affine, "o--", color=f"C{number}", alpha=0.5, label=f"{name}: affine")
            axis.axhline(getattr(floors[name], key), color=f"C{number}", lw=0.8, ls=":")
        axis.axhline(target, color="k", lw=1, label="target")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.yaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1, 2, 5)))
        for which in (axis.xaxis, axis.yaxis):
            which.set_major_formatter(matplotlib.ticker.ScalarFormatter())
            which.set_minor_formatter(matplotlib.ticker.NullFormatter())
        axis.set_xticks(counts, [str(c) for c in counts])
        axis.set_xlabel("fitting trials (5 s each)")
        axis.set_title(f"held-out composite: {label}", fontsize=10)
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Calibrated odometry against fitting trials (dotted: the measure's floor)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ers210")
    parser.add_argument("--gaits", default="ers210-trot,ers210-fast")
    parser.add_argument("--counts", default="30,60,120,240")
    parser.add_argument("--variation", type=int, default=5)
    parser.add_argument("--other", type=int, default=6, help="the other robot's variation")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--cache", type=Path, help="keep walked trials here (pickles)")
    parser.add_argument("--no-parallel", action="store_true", help="skip the timing")
    parser.add_argument("--parallel-only", action="store_true", help="only the timing")
    parser.add_argument(
        "--composite-only", action="store_true", help="no fitting trials along the axes"
    )
    parser.add_argument("--images", type=Path, default=ROOT / "docs" / "images")
    arguments = parser.parse_args()
    counts = [int(c) for c in arguments.counts.split(",")]
    robot = robots.load(arguments.robot)
    started = time.perf_counter()
    machine = f"{platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} CPUs"
    only = " --composite-only" if arguments.composite_only else ""
    print(
        f"<!-- bench/bench_calibrate.py --gaits {arguments.gaits} --counts {arguments.counts} "
        f"--variation {arguments.variation} --other {arguments.other}{only}, "
        f"{datetime.date.today()}, {machine} -->"
    )
    if arguments.parallel_only:
        print_parallel(robot, gait_module.resolve(arguments.gaits.split(",")[0], robot))
        return
    curves, floors = {}, {}
    for number, name in enumerate(arguments.gaits.split(",")):
        gait = gait_module.resolve(name, robot)
        subject = Robot(
            robot, gait, arguments.variation, arguments.jobs, arguments.cache,
            arguments.composite_only,
        )  # fmt: skip
        held = subject.held_out()
        rows = learning(subject, counts, held)
        print_learning(subject, rows, held)
        curves[name] = rows

        sixty = next((row for row in rows if row["count"] == 60), rows[0])
        other = Robot(
            robot, gait, arguments.other, arguments.jobs, arguments.cache,
            arguments.composite_only,
        )  # fmt: skip
        print_other(other, sixty, arguments.variation)
        floors[name] = print_floor(subject, held, rows, max(counts))
        if number == 0 and not arguments.composite_only:
            print_sweep(subject)
            report.figure(
                report.held_out(held, sixty["choice"].calibration),
                held,
                sixty["choice"].calibration,
                arguments.images / "calibration.png",
                f"{name}, variation {arguments.variation}: {sixty['choice'].label}, "
                f"{sixty['count']} fitting trials",
            )
    if not arguments.composite_only:
        draw_learning(curves, floors, arguments.images / "calibration-trials.png")
    if not arguments.no_parallel:
        print_parallel(robot, gait_module.resolve(arguments.gaits.split(",")[0], robot))
    print(f"\n(bench took {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
