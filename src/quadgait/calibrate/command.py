"""`quadgait calibrate`: fit the odometry's calibration of a gait on one robot and floor.

    quadgait calibrate --gait ers210-trot --variation 5 --trials 60 -o calib.yaml

Walks `--trials` simulated trials, each at one command drawn over the gait's step-limit region
(all three components combined; every fourth along one axis), in parallel worker processes
with a progress bar; chooses a model by cross-validation on those trials (`fitting`); reports
it on held-out trials of each kind (`report`), drawn from another seed and never fitted;
writes the calibration beside the gait file (`calibration.beside`), where the robot loads it
with the gait, or to `-o`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
from tqdm import tqdm

from quadgait import calibration, robots
from quadgait import gait as gait_module
from quadgait.calibrate import fitting, report, trials
from quadgait.gait import Gait

SETTLE = 1.0
"""Seconds each trial walks before it is measured (the command ramps up over the first half)."""


def add_parser(
    commands,
    robot_option: Callable[[argparse.ArgumentParser], None],
    gait_option: Callable[[argparse.ArgumentParser], None],
) -> None:
    calibrate = commands.add_parser(
        "calibrate",
        help="fit the odometry's calibration of a gait from simulated trials",
        description=(
            "Walk the simulated robot at many commands spread over the gait's step limits, fit "
            "the velocity its body really makes for each command (the affine map, or a richer "
            "model where cross-validation on the fitting trials says it earns its keep), and "
            "report plain and calibrated odometry on held-out trials of straight, sideways, "
            "turning and composite motion. A calibration belongs to one robot and floor: "
            "--variation SEED makes a robot whose servo strengths, weight distribution and "
            "floor differ. The result is written beside the gait file (NAME.calibration.yaml "
            "beside NAME.yaml), where the robot loads it with the gait, or to -o."
        ),
    )
    robot_option(calibrate)
    gait_option(calibrate)
    calibrate.add_argument(
        "--variation",
        type=int,
        metavar="SEED",
        help="a robot unlike the nominal one: servo strengths, centre of mass, added mass and "
        "floor friction drawn from SEED (default: the nominal robot)",
    )
    calibrate.add_argument(
        "--floor-friction", type=float, metavar="F", help="the floor's friction (robot file's)"
    )
    calibrate.add_argument("--trials", type=int, default=60, help="fitting trials, at least 5 (60)")
    calibrate.add_argument(
        "--seconds",
        type=float,
        default=5.0,
        help=f"each fitting trial's length, s, the first {SETTLE:g} s unmeasured (5)",
    )
    calibrate.add_argument(
        "--held-out", type=int, default=10, metavar="K", help="held-out trials per kind (10)"
    )
    calibrate.add_argument(
        "--held-out-seconds", type=float, default=8.0, help="each held-out trial's length, s (8)"
    )
    calibrate.add_argument(
        "--seed", type=int, default=0, help="seed of the fitting trials' commands (0)"
    )
    calibrate.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help=f"worker processes walking the trials (default: the CPUs, {os.cpu_count()})",
    )
    calibrate.add_argument("--plot", help="draw the held-out errors and paths to this PNG")
    calibrate.add_argument("--json", action="store_true", help="print one line of JSON")
    calibrate.add_argument("--quiet", action="store_true", help="no progress bar")
    calibrate.add_argument(
        "-o", "--output", help="calibration file (default: beside the gait file)"
    )
    calibrate.set_defaults(run=run)


def run(arguments: argparse.Namespace) -> None:
    robot = robots.load(arguments.robot)
    gait_name = arguments.gait or robot.default_gait
    gait = gait_module.resolve(gait_name, robot)
    _check(arguments, gait)
    output = (
        Path(arguments.output) if arguments.output else calibration.beside(_gait_file(gait_name))
    )
    body = trials.variation(robot, arguments.variation, arguments.floor_friction)
    friction = body.floor_friction or robot.paw_friction
    walked, held = _walk(arguments, robot, gait, body)
    standing = [trial for trial in walked if not trial.fell]
    if len(standing) < max(5, len(walked) // 2):
        raise ValueError(
            f"the robot fell in {len(walked) - len(standing)} of {len(walked)} fitting "
            f"trials: gait {gait.name!r} does not walk on it"
        )
    held = [trial for trial in held if not trial.fell]
    about = {"robot": robot.name, "gait": gait.name, "variation": arguments.variation}
    choice = fitting.choose(
        standing, trials.axis_scales(robot, gait), floor_friction=friction, **about
    )
    calibration.save(choice.calibration, output)
    found = report.held_out(held, choice.calibration)
    variation = "nominal" if arguments.variation is None else f"variation {arguments.variation}"
    if arguments.plot:
        title = (
            f"{robot.name} {gait.name}, {variation} robot: {choice.label}, {len(standing)} trials"
        )
        report.figure(found, held, choice.calibration, arguments.plot, title)
    if arguments.json:
        print(json.dumps(_summary(arguments, choice, found, standing, walked, output)))
        return
    print(f"{robot.title}, gait {gait.name!r}, {variation} robot, floor friction {friction:g}")
    fell = len(walked) - len(standing)
    print(
        f"{len(standing)} fitting trials of {arguments.seconds:g} s"
        + (f" ({fell} fell, left out)" if fell else "")
        + f"; held out: {len(held)} of {arguments.held_out_seconds:g} s, from another seed"
    )
    print(f"model: {choice.label} (least {fitting.FOLDS}-fold cross-validated error)")
    for line in report.lines(found):
        print("  " + line)
    print(f"wrote {output}" + (f" and {arguments.plot}" if arguments.plot else ""))


def _walk(arguments, robot, gait, body) -> tuple[list[trials.Trial], list[trials.Trial]]:
    """The fitting trials and the held-out ones (from another seed), with a progress bar."""
    kinds = trials.fitting_kinds(arguments.trials)
    held_kinds = [kind for kind in trials.KINDS for _ in range(arguments.held_out)]
    planned = trials.commands(robot, gait, kinds, np.random.default_rng(arguments.seed))
    held_seed = arguments.seed + trials.HELD_OUT_SEED_OFFSET
    held_planned = trials.commands(robot, gait, held_kinds, np.random.default_rng(held_seed))
    total = len(kinds) + len(held_kinds)
    with tqdm(total=total, unit="trial", disable=arguments.quiet, leave=False) as bar:
        walk = {"jobs": arguments.jobs, "settle": SETTLE, "progress": bar.update}
        walked = trials.run(robot, gait, kinds, planned, body, arguments.seconds, **walk)
        held = trials.run(
            robot, gait, held_kinds, held_planned, body, arguments.held_out_seconds, **walk
        )
    return walked, held


def _summary(arguments, choice, found, standing, walked, output) -> dict:
    composite = found.get("composite")
    return {
        "uncalibrated": composite["uncalibrated"].as_dict() if composite else None,
        "calibrated": composite["calibrated"].as_dict() if composite else None,
        "trials": len(standing),
        "fell": len(walked) - len(standing),
        "model": choice.label,
        "held_out": {
            kind: {name: errors.as_dict() for name, errors in pair.items()}
            for kind, pair in found.items()
        },
        "cross_validation": {
            label: None if errors is None else round(fitting.score(errors), 3)
            for label, errors in choice.cross_validated.items()
        },
        "seconds": {"fitting": arguments.seconds, "held_out": arguments.held_out_seconds},
        "output": str(output),
        "plot": arguments.plot,
    }


def _gait_file(name_or_path: str) -> Path:
    """The gait's file: the one named, or the shipped preset's."""
    if name_or_path.endswith((".yaml", ".yml")) or os.sep in name_or_path:
        return Path(name_or_path)
    return gait_module.PRESETS_DIR / f"{name_or_path}.yaml"


def _check(arguments: argparse.Namespace, gait: Gait) -> None:
    """Clear refusals of options that cannot make a calibration."""
    if arguments.trials < 5:
        raise ValueError(
            f"--trials must be at least 5 (the affine map has 4 terms and cross-validation "
            f"holds some out), got {arguments.trials}"
        )
    if arguments.held_out < 1:
        raise ValueError(f"--held-out must be at least 1 trial per kind, got {arguments.held_out}")
    if arguments.jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {arguments.jobs}")
    if arguments.variation is not None and arguments.variation < 0:
        raise ValueError(f"--variation must be a seed of 0 or more, got {arguments.variation}")
    friction = arguments.floor_friction
    if friction is not None and not (math.isfinite(friction) and friction > 0):
        raise ValueError(f"--floor-friction must be positive, got {friction}")
    shortest = SETTLE + 2 * gait.period  # two whole gait periods measured
    for option, seconds in (
        ("--seconds", arguments.seconds),
        ("--held-out-seconds", arguments.held_out_seconds),
    ):
        if not (math.isfinite(seconds) and seconds >= shortest):
            raise ValueError(
                f"{option} must be at least {shortest:.2f} s: {SETTLE:g} s of settling and two "
                f"periods of gait {gait.name!r} measured ({gait.period:g} s each), got {seconds}"
            )
