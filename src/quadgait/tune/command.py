"""`quadgait tune`: search for the fastest honest gait of a robot, and verify what it found.

    quadgait tune --robot ers210 --objective forward --trials 600 -o ers210-fast.yaml

Runs an Optuna study (`quadgait.tune.study`) with a progress bar; Ctrl-C stops cleanly and
keeps the best so far; the same command again continues the study. Then the best gait is
verified on robots and conditions the search never saw, and a report is written beside it.
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import os
import shlex
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from quadgait import gait as gait_module
from quadgait import robots
from quadgait.stopping import STOPPED, StopOnSignal, Stopped
from quadgait.tune import report, results, space, study
from quadgait.tune.objective import OBJECTIVES


def add_parser(commands, robot_option: Callable[[argparse.ArgumentParser], None]) -> None:
    tune = commands.add_parser(
        "tune",
        help="search for the fastest honest gait in simulation (Optuna, CMA-ES)",
        description=(
            "Search gait parameters for speed on the simulated robot. Each trial walks one gait "
            "at its largest command on several simulated robots (varied servos, masses and "
            "centres of mass), each under the robust set's conditions (time steps 2 and 1 ms, "
            "frictions 0.6-1.2, uneven floors with ridges, steps and bumps, servo gains ±30% "
            "and latency ±1 frame), and scores the worst measured speed, upright, penalising a "
            "body that makes less than 80% of its command and joints past their motors' limits. "
            "The best gait is verified on fresh robots and conditions and written to OUTPUT with "
            "a report beside it. Stop with Ctrl-C; the same command continues the study. Watch "
            "it live with `optuna-dashboard STORAGE`."
        ),
    )
    robot_option(tune)
    tune.add_argument(
        "--objective",
        choices=tuple(OBJECTIVES),
        default="forward",
        help="what to maximise: one direction, or omni (all four against the paper's figures)",
    )
    tune.add_argument("--trials", type=int, default=300, help="finished trials wanted (300)")
    tune.add_argument(
        "--start",
        help="gait to start from and to take unsearched fields from (default: the "
        "robot's shipped fast gait, else its trot)",
    )
    tune.add_argument("--space", help="search space file (default: the one shipped for the robot)")
    tune.add_argument(
        "--storage",
        help="Optuna storage URL (default: sqlite file beside OUTPUT); "
        "postgresql://... lets workers on several machines join one study",
    )
    tune.add_argument("--study", help="study name (default: ROBOT-OBJECTIVE-SAMPLER)")
    tune.add_argument("--jobs", type=int, default=1, help="worker processes on this machine (1)")
    tune.add_argument(
        "--heartbeat",
        type=int,
        default=study.storage_module.HEARTBEAT,
        metavar="SECONDS",
        help="how often a worker tells the storage its running trials live (60 s); a trial "
        f"silent for {study.storage_module.GRACE} heartbeats is a dead worker's, and the "
        "others fail it",
    )
    _search_options(tune)
    tune.add_argument(
        "--finalists",
        type=int,
        default=8,
        help="the search's best trials, walked again on 6 fresh robots 1.5 times longer to "
        "choose the result (8; 1: take the search's best as it is)",
    )
    tune.add_argument("--no-verify", action="store_true", help="skip the verification runs")
    tune.add_argument("--quiet", action="store_true", help="no progress bar")
    tune.add_argument("-o", "--output", required=True, help="the best gait's file (.yaml)")
    tune.set_defaults(run=run)


def _search_options(tune: argparse.ArgumentParser) -> None:
    """How the search samples and how each trial walks."""
    tune.add_argument("--seed", type=int, default=0, help="sampler and robot-variation seed (0)")
    tune.add_argument(
        "--sampler", choices=study.SAMPLERS, default="cmaes", help="search method (cmaes)"
    )
    tune.add_argument(
        "--robots",
        type=int,
        default=3,
        help="simulated robots per trial: the nominal one and ROBOTS-1 varied ones (3)",
    )
    tune.add_argument("--seconds", type=float, default=4.0, help="simulated seconds a run (4)")
    tune.add_argument("--batch", type=int, default=8, help="trials simulated together (8)")
    tune.add_argument(
        "--sigma",
        type=float,
        default=0.1,
        help="CMA-ES first step, as a share of each parameter's range (0.1): small to refine "
        "the start gait, larger to roam",
    )


def settings_from(arguments: argparse.Namespace) -> study.Settings:
    robot = robots.load(arguments.robot)
    search = space.load(arguments.space, robot) if arguments.space else space.shipped(robot)
    start = gait_module.resolve(arguments.start or _default_start(robot), robot)
    output = Path(arguments.output)
    if output.suffix not in {".yaml", ".yml"}:
        raise ValueError(f"--output must be a .yaml gait file, got {output}")
    if arguments.jobs < 1:
        raise ValueError("--jobs must be at least 1")
    return study.Settings(
        robot=robot,
        space=search,
        start=start,
        objective=arguments.objective,
        trials=arguments.trials,
        output=output,
        storage=arguments.storage,
        study=arguments.study,
        seed=arguments.seed,
        sampler=arguments.sampler,
        robots=arguments.robots,
        seconds=arguments.seconds,
        batch=arguments.batch,
        sigma=arguments.sigma,
        threads=max(1, (os.cpu_count() or 1) // arguments.jobs),
        heartbeat=arguments.heartbeat,
    )


def _default_start(robot: robots.Robot) -> str:
    shipped = {path.stem for path in gait_module.gait_files()}
    for name in (f"{robot.name}-fast", f"{robot.name}-trot"):
        if name in shipped:
            return name
    return "trot"


STOPPING = (
    "stopping: the running batch is dropped, then the best gait so far and its report are "
    "written (the finalists' runs and the verification are skipped)"
)
"""What `tune` says at the first Ctrl-C (or SIGTERM)."""


def run(arguments: argparse.Namespace) -> int:
    settings = settings_from(arguments)
    settings.output.parent.mkdir(parents=True, exist_ok=True)
    with StopOnSignal(STOPPING) as stop:
        the_study = study.open_study(settings)
        done = len(results.completed(the_study))
        print(
            f"study {settings.study_name!r} in {settings.storage_url}: {done} of "
            f"{settings.trials} trials done; {len(settings.space.parameters)} parameters "
            f"from {settings.space.source} (Ctrl-C stops and keeps the best so far)",
            file=sys.stderr,
        )
        helpers = _start_helpers(settings, arguments.jobs - 1, stop)
        started = time.monotonic()
        bar = _bar(settings, done, arguments.quiet)
        try:
            study.work(settings, the_study, bar.update if bar else None, lambda: stop.requested)
        finally:
            if bar:
                bar.close()
            if stop.requested:
                _stop_helpers(helpers)
            for helper in helpers:
                helper.join(timeout=None if not stop.requested else 30)
        if stop.requested:
            print("stopped: keeping the trials finished so far", file=sys.stderr)
        return _finish(settings, the_study, arguments, stop, time.monotonic() - started)


def _finish(settings, the_study, arguments, stop: StopOnSignal, elapsed: float) -> int:
    """Choose, write, verify and report. A stop requested before or during the finalists'
    runs or the verification skips what is left of them; the gait and report are written
    whenever a trial finished."""
    best, trial, finalists = _choose(settings, the_study, arguments.finalists, stop)
    if best is None:
        print("no trial finished: nothing to write", file=sys.stderr)
        return STOPPED if stop.requested else 1
    gait_module.save(best, settings.output)
    print(f"wrote {settings.output}", file=sys.stderr)
    verification = None
    if not arguments.no_verify and not stop.requested:
        print("verifying on fresh robots and conditions ...", file=sys.stderr)
        try:
            verification = report.verify(
                settings.robot,
                best,
                settings.objective,
                settings.seed,
                threads=settings.threads,
                should_stop=lambda: stop.requested,
            )
        except Stopped:
            print("verification stopped: the report says it was not verified", file=sys.stderr)
    recorded = None
    if verification is not None and not stop.requested:
        path = settings.output.with_suffix("").with_name(
            settings.output.with_suffix("").name + ".verification.mcap"
        )
        try:
            _, described = report.record_verification(
                settings.robot,
                best,
                settings.objective,
                settings.seed,
                path,
                should_stop=lambda: stop.requested,
            )
            recorded = {"path": str(path), "run": described}
            print(f"wrote {path} (one verification run: {described})", file=sys.stderr)
        except (Stopped, ValueError, OSError) as error:
            print(f"verification recording not written: {error}", file=sys.stderr)
    numbers, best_values = results.history(the_study)
    speeds = _honest_speeds(settings, the_study)
    summary = {
        "command": "quadgait tune " + " ".join(shlex.quote(a) for a in _tune_arguments()),
        "date": study.timestamp(),
        "robot": settings.robot.name,
        "objective": settings.objective,
        "sampler": settings.sampler,
        "seed": settings.seed,
        "trials": len(results.completed(the_study)),
        "wall_seconds": results.wall_time(the_study),
        "session_seconds": elapsed,
        "best_trial": trial.number,
        "best_value": trial.value,
        "finalists": finalists,
        "finalist_robots": FINALIST_ROBOTS,
        "interrupted": stop.requested,
        "storage": settings.storage_url,
        "study": settings.study_name,
        "verification_recording": recorded,
    }
    paths = report.write(
        settings.output,
        settings.robot,
        best,
        settings.objective,
        summary,
        verification,
        numbers,
        best_values,
        speeds,
    )
    print("wrote " + ", ".join(str(path) for path in paths), file=sys.stderr)
    if verification is not None:
        for one in verification.score.directions:
            unit = "rad/s" if one.direction == "turn" else "m/s"
            print(
                f"verified {one.direction}: {one.speed:.3f} {unit} (worst of "
                f"{len(report.VERIFY_PHYSICS) * verification.robots} runs), swing contact "
                f"{one.swing_contact:.1%}, upright {'yes' if one.upright else 'no'}"
            )
        if not verification.honest:
            print("the best gait did not hold up as honest on fresh robots", file=sys.stderr)
    if stop.requested:
        print("stopped", file=sys.stderr)
        return STOPPED
    return 0


FINALIST_ROBOTS = 6


def _choose(settings: study.Settings, the_study, count: int, stop: StopOnSignal):
    """The result: of the search's `count` best trials, the best on fresh robots (the
    search's best when a stop was asked for before or while they walk).

    Returns (gait, its trial, the finalists' rows for the report)."""
    trials = results.top_trials(the_study, max(1, count))
    if not trials:
        return None, None, []
    name, text = settings.output.stem, study.description(settings)
    gaits = [results.gait_of(trial, name, text) for trial in trials]
    if len(trials) == 1 or stop.requested:
        return gaits[0], trials[0], []
    print(
        f"walking the {len(trials)} best trials again on {FINALIST_ROBOTS} fresh robots ...",
        file=sys.stderr,
    )
    try:
        scores = _rerank(settings, gaits, stop)
    except Stopped:
        print("finalists' runs stopped: taking the search's best trial", file=sys.stderr)
        return gaits[0], trials[0], []
    best = max(range(len(trials)), key=lambda i: (scores[i].value, -trials[i].number))
    rows = [
        {"trial": t.number, "search": t.value, "fresh": score.value}
        for t, score in zip(trials, scores, strict=True)
    ]
    return gaits[best], trials[best], rows


def _rerank(settings: study.Settings, gaits, stop: StopOnSignal):
    return report.rerank(
        settings.robot,
        gaits,
        settings.objective,
        settings.seed,
        robots=FINALIST_ROBOTS,
        seconds=1.5 * settings.seconds,
        swing_contact_limit=settings.space.swing_contact,
        tilt_limit=settings.space.tilt,
        threads=settings.threads,
        should_stop=lambda: stop.requested,
    )


def _tune_arguments() -> list[str]:
    """This process's `quadgait tune` options, for the report (empty when not run so)."""
    arguments = sys.argv[1:]
    return arguments[arguments.index("tune") + 1 :] if "tune" in arguments else []


def _honest_speeds(settings: study.Settings, the_study) -> np.ndarray:
    """Best speed so far along the objective's first direction among honest trials."""
    trials = sorted(results.completed(the_study), key=lambda t: t.number)
    directions = OBJECTIVES[settings.objective]
    best, values = 0.0, []
    for trial in trials:
        speed = results.honest_speed(trial, directions, settings.space.swing_contact)
        best = max(best, speed) if speed is not None else best
        values.append(best)
    return np.array(values)


def _bar(settings: study.Settings, done: int, quiet: bool):
    if quiet:
        return None
    from tqdm import tqdm

    bar = tqdm(total=settings.trials, initial=done, unit="trial", dynamic_ncols=True)

    class Bar:
        def update(self, progress: study.Progress) -> None:
            bar.n = progress.done
            if progress.best is not None:
                speeds = ", ".join(f"{k} {v:.3f}" for k, v in progress.best_speeds.items())
                bar.set_postfix_str(f"best {progress.best:.3f} ({speeds})")
            bar.refresh()

        def close(self) -> None:
            bar.close()

    return Bar()


def _start_helpers(settings: study.Settings, count: int, stop: StopOnSignal) -> list:
    """`count` more worker processes on the study. They ignore Ctrl-C (the terminal sends it
    to them too) and stop when this process asks them to (SIGTERM, at its first stop); this
    process's second Ctrl-C kills them with it."""
    context = multiprocessing.get_context("spawn")
    helpers = [context.Process(target=_helper, args=(settings,), daemon=True) for _ in range(count)]
    for helper in helpers:
        helper.start()
    stop.on_request(lambda: _stop_helpers(helpers))
    stop.on_abort(lambda: [helper.kill() for helper in helpers if helper.is_alive()])
    return helpers


def _stop_helpers(helpers: list) -> None:
    """Ask each helper to stop, once: a second SIGTERM would abort it at once (`_helper`),
    before it fails its own running trials (this is called at the first Ctrl-C and again as
    this worker ends)."""
    for helper in helpers:
        if helper.is_alive() and not getattr(helper, "asked_to_stop", False):
            helper.asked_to_stop = True
            with contextlib.suppress(OSError):
                os.kill(helper.pid, signal.SIGTERM)


def _helper(settings: study.Settings) -> None:
    """A second worker process on the same study (`--jobs`): SIGTERM from the first stops
    it after (or within) its running batch; a second SIGTERM ends it at once. It stops the
    same way when the command that started it is gone without asking (killed: a run the
    machine's memory could not hold was ended by the kernel, and its helper walked on alone
    for a quarter of an hour, its 12 GB and a core with it)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    with StopOnSignal(None, signals=(signal.SIGTERM,)) as stop:

        def should_stop() -> bool:
            if not stop.requested and os.getppid() != parent:
                print(
                    f"quadgait tune: worker {os.getpid()}: the command that started it "
                    f"(pid {parent}) is gone; stopping",
                    file=sys.stderr,
                    flush=True,
                )
                stop.request()
            return stop.requested

        study.work(settings, study.open_study(settings), should_stop=should_stop)
