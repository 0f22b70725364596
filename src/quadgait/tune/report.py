"""Does the best gait hold up, and what did the search do? Verification and the report.

A search's own figure flatters its best gait: that gait won among many on the same few
robots. So the search's best few (its finalists) are first walked again on more robots than
the search used, drawn afresh (`rerank`), and the best of them there is the result. `verify`
then walks that one again, for longer, on robots and physics conditions the search never
saw (fresh `Variation`s from another seed; time steps down to 0.5 ms; other floor
frictions), and that figure is the one reported. `write` leaves beside the output gait file:

* ``<name>.report.md`` — the gait's parameters, its verification figures per direction (worst
  measured speed, swing contact, tilt, joint speed and torque percentiles against the limits),
  the trials, the time, and how to reproduce each figure;
* ``<name>.report.png`` — best score and best honest speed against trial number;
* ``<name>.report.json`` — the same figures for scripts;
* ``<name>.verification.mcap`` — one verification run, recorded (`record_verification`): the
  first fresh robot at the first physics condition, walking the objective's first direction
  at its largest command (docs/recordings.md: open it in Foxglove, `quadgait replay`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from quadgait import feasibility, stopping
from quadgait.files import write_atomically
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import Robot
from quadgait.sim.conditions import VERIFY_CONDITIONS
from quadgait.sim.recording import Recording
from quadgait.sim.run import walk
from quadgait.tune.objective import (
    OBJECTIVES,
    Conditions,
    DirectionScore,
    Score,
    evaluate,
    honest,
    reference,
)

VERIFY_PHYSICS = VERIFY_CONDITIONS
"""The verification's conditions (`quadgait.sim.conditions`); the search sees none of them."""
VERIFY_SEED_OFFSET = 10_000
"""Verification robots are drawn from seed + this, never from the search's seed."""
RERANK_SEED_OFFSET = 5_000
"""The finalists' robots are drawn from seed + this: neither the search's nor verification's."""


def rerank(
    robot: Robot,
    gaits: list[Gait],
    objective: str,
    seed: int,
    robots: int = 6,
    seconds: float = 6.0,
    swing_contact_limit: float = 1.0,
    tilt_limit: float = math.radians(15.0),
    threads: int = 0,
    should_stop: Callable[[], bool] = stopping.requested,
) -> list[Score]:
    """Score the finalists on `robots` robots drawn afresh (the nominal one among them) ×
    the search's physics conditions, longer runs; their scores, in order."""
    conditions = Conditions.robust(robot, robots, seed + RERANK_SEED_OFFSET, seconds=seconds)
    return evaluate(
        robot,
        gaits,
        objective,
        conditions,
        swing_contact_limit,
        tilt_limit,
        threads,
        should_stop=should_stop,
    )


@dataclass
class Verification:
    score: Score
    robots: int
    seconds: float
    seed: int
    swing_contact_limit: float

    @property
    def honest(self) -> bool:
        return honest(self.score, self.swing_contact_limit)


def verify(
    robot: Robot,
    gait: Gait,
    objective: str,
    seed: int,
    robots: int = 4,
    seconds: float = 8.0,
    swing_contact_limit: float = 1.0,
    tilt_limit: float = math.radians(15.0),
    threads: int = 0,
    should_stop: Callable[[], bool] = stopping.requested,
) -> Verification:
    """Walk the gait on `robots` fresh simulated robots × `VERIFY_PHYSICS`, `seconds` each."""
    conditions = Conditions.robust(
        robot, robots + 1, seed + VERIFY_SEED_OFFSET, seconds=seconds, physics=VERIFY_PHYSICS
    )
    fresh = Conditions(conditions.variations[len(VERIFY_PHYSICS) :], seconds, conditions.settle)
    [score] = evaluate(
        robot,
        [gait],
        objective,
        fresh,
        swing_contact_limit,
        tilt_limit,
        threads,
        should_stop=should_stop,
    )
    return Verification(score, robots, seconds, seed + VERIFY_SEED_OFFSET, swing_contact_limit)


def record_verification(
    robot: Robot,
    gait: Gait,
    objective: str,
    seed: int,
    path: Path,
    seconds: float = 8.0,
    should_stop: Callable[[], bool] = stopping.requested,
) -> tuple[Recording, str]:
    """Walk again, and record at `path` (MCAP), the first of `verify`'s runs of its first
    direction: the first fresh robot at the first `VERIFY_PHYSICS` condition, the largest
    command the step limits allow. One run of the 4 × robots, to keep it cheap. The
    recording, and what was recorded in words."""
    # Drawing 2 robots from the verification's seed gives its first fresh one (the second).
    conditions = Conditions.robust(
        robot, 2, seed + VERIFY_SEED_OFFSET, seconds=seconds, physics=VERIFY_PHYSICS
    )
    variation = conditions.variations[len(VERIFY_PHYSICS)]
    direction = OBJECTIVES[objective][0]
    arrays = GaitArrays.of(robot, [gait])
    command = feasibility.largest_command(arrays, feasibility.step_limits(robot, arrays), direction)
    _, recording = walk(
        robot,
        gait,
        command[0],
        seconds,
        conditions.settle,
        variation,
        record=True,
        should_stop=should_stop,
    )
    recording.save_mcap(path, robot.joint_names, "quadgait tune (verification)")
    described = (
        f"the first fresh robot, {VERIFY_PHYSICS[0].describe()}, {direction} at its "
        f"largest command, {seconds:g} s"
    )
    return recording, described


MARKS = {
    ("ers210", "forward"): {"paper, 2003": 224.0, "best real ERS-210 walk known": 296.5},
}
"""Figures drawn across the report's plot, by (robot, objective), in the plot's unit."""


def plot(
    numbers: np.ndarray,
    best: np.ndarray,
    speeds: np.ndarray,
    title: str,
    unit: str,
    marks: dict[str, float] | None = None,
):
    """Best score so far, and best honest speed so far, against trial number."""
    figure, axes = plt.subplots(figsize=(7, 4), layout="constrained")
    axes.step(numbers, best, where="post", linewidth=3, alpha=0.5, label="best score")
    axes.set_xlabel("trial")
    axes.set_ylabel("score (share of the reference figure, less penalties)")
    axes.grid(alpha=0.3)
    if len(speeds):
        twin = axes.twinx()
        twin.step(numbers, speeds, where="post", color="tab:orange", label=f"best honest {unit}")
        for style, (label, value) in zip((":", "--"), (marks or {}).items(), strict=False):
            twin.axhline(value, color="grey", linestyle=style, label=f"{label}: {value:g}")
        twin.set_ylabel(unit)
        lines = axes.get_lines() + twin.get_lines()
        axes.legend(lines, [line.get_label() for line in lines], loc="lower right")
    axes.set_title(title)
    return figure


def write(
    output: Path,
    robot: Robot,
    gait: Gait,
    objective: str,
    summary: dict,
    verification: Verification | None,
    numbers: np.ndarray,
    best: np.ndarray,
    speeds: np.ndarray,
) -> list[Path]:
    """Write the report files beside `output`; return their paths."""
    stem = output.with_suffix("")
    unit = "rad/s" if objective == "turn" else "mm/s"
    scale = 1.0 if objective == "turn" else 1000.0
    figure = plot(
        numbers,
        best,
        speeds * scale,
        f"{gait.name}: quadgait tune {objective}",
        unit,
        MARKS.get((robot.name, objective)),
    )
    picture = Path(f"{stem}.report.png")
    partial = picture.with_name(picture.name + ".partial.png")
    figure.savefig(partial, dpi=110)
    plt.close(figure)
    partial.replace(picture)
    data = {
        **summary,
        "gait": gait.model_dump(mode="json"),
        "verification": None
        if verification is None
        else {
            "honest": verification.honest,
            "robots": verification.robots,
            "seconds": verification.seconds,
            "seed": verification.seed,
            "physics": [condition.describe() for condition in VERIFY_PHYSICS],
            **verification.score.as_dict(),
        },
    }
    json_path = Path(f"{stem}.report.json")
    write_atomically(json_path, json.dumps(data, indent=1) + "\n")
    markdown = Path(f"{stem}.report.md")
    write_atomically(markdown, _markdown(output, robot, gait, objective, summary, verification))
    return [markdown, picture, json_path]


def _swing_rule(limit: float) -> str:
    return "" if limit >= 1 else f", swing contact ≤ {limit:.0%}"


def _markdown(
    output: Path,
    robot: Robot,
    gait: Gait,
    objective: str,
    summary: dict,
    verification: Verification | None,
) -> str:
    lines = [
        f"# {gait.name}: tuned for {objective} on {robot.title}",
        "",
        f"Made by `{summary['command']}` on {summary['date']}.",
        f"Trials: {summary['trials']} finished ({summary['sampler']}, seed {summary['seed']}), "
        f"{summary['wall_seconds']:.0f} s of search; chosen trial {summary['best_trial']}, "
        f"search score {summary['best_value']:.3f}."
        + (" Stopped early (Ctrl-C)." if summary.get("interrupted") else ""),
        "",
        *_finalists(summary),
        "## Verification",
        "",
    ]
    if verification is None:
        why = "stopped early: Ctrl-C skips it" if summary.get("interrupted") else "--no-verify"
        lines.append(f"Not verified ({why}).")
    else:
        physics = "; ".join(condition.describe() for condition in VERIFY_PHYSICS)
        lines += [
            f"{verification.robots} fresh simulated robots (seed {verification.seed}) × "
            f"{len(VERIFY_PHYSICS)} physics conditions ({physics}), {verification.seconds:g} s "
            "each; worst run shown. Honest (upright on every floor, no joint past its motor's "
            f"limits{_swing_rule(verification.swing_contact_limit)}): "
            f"**{'yes' if verification.honest else 'no'}**.",
            "",
            "Measured: the speed made good along the direction (a translation that also turns "
            "keeps sin θ / θ of its speed, θ the rad turned per metre, less the speed it "
            "drifted across: the last two columns).",
            "",
            "| direction | command | measured (worst) | reference | share | swing contact "
            "| roll / pitch max | past no-load speed | past stall torque | turned per metre "
            "| drifted across |",
            "| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |",
        ]
        for one in verification.score.directions:
            unit = "rad/s" if one.direction == "turn" else "m/s"
            lines.append(
                f"| {one.direction} | {one.command:.3f} {unit} | **{one.speed:.3f} {unit}** "
                f"| {reference(robot)[one.direction]:g} | {one.share_of_reference:.2f} "
                f"| {one.swing_contact:.1%} | {math.degrees(one.roll_max):.1f}° / "
                f"{math.degrees(one.pitch_max):.1f}° | {one.over_no_load_speed:.2%} "
                f"| {one.over_stall_torque:.2%} | {_turned(one)} | {_drifted(one)} |"
            )
        lines += [
            "",
            "Joints, 99th percentile over every physics step (worst direction). The no-load "
            "speed and stall torque are the robot file's; the varied robots' servos differ "
            "from them (`Variation.sample`), and each run is judged against its own servos: "
            'the "past" columns above.',
            "",
        ]
        lines += _joint_table(robot, verification.score)
        recorded = summary.get("verification_recording")
        if recorded:
            lines += [
                "",
                f"One run recorded: `{recorded['path']}` ({recorded['run']}); open it in "
                "Foxglove (docs/recordings.md) or `quadgait replay --physics` it.",
            ]
    lines += [
        "",
        "## Parameters",
        "",
        "```yaml",
        gait.to_yaml().strip(),
        "```",
        "",
        "Reproduce one figure: `quadgait walk --robot "
        f"{robot.name} --gait {output} --max {OBJECTIVES[objective][0]} --seconds 8 --robust`.",
        "",
    ]
    return "\n".join(lines)


def _finalists(summary: dict) -> list[str]:
    rows = summary.get("finalists") or []
    if not rows:
        return []
    lines = [
        f"The search's {len(rows)} best trials, walked again on {summary['finalist_robots']} "
        "robots drawn afresh × the search's physics conditions; the best there was chosen:",
        "",
        "| trial | search score | score on fresh robots |",
        "| ---: | ---: | ---: |",
    ]
    for row in rows:
        mark = " (chosen)" if row["trial"] == summary["best_trial"] else ""
        lines.append(f"| {row['trial']}{mark} | {row['search']:.3f} | {row['fresh']:.3f} |")
    return [*lines, ""]


def _drifted(one: DirectionScore) -> str:
    """A translation's uncommanded walk across its direction, m/s ("—" for turning)."""
    return "—" if one.direction == "turn" else f"{one.drift:.3f} m/s"


def _turned(one: DirectionScore) -> str:
    """A direction's uncommanded turn per metre walked, in °/m ("—" for turning itself)."""
    if one.direction == "turn":
        return "—"
    return f"{math.degrees(one.turn_per_metre):.0f}°/m"


def _joint_table(robot: Robot, score: Score) -> list[str]:
    speeds = np.max([one.joint_speed_p99 for one in score.directions], axis=0)
    torques = np.max([one.torque_p99 for one in score.directions], axis=0)
    rows = [
        "| joint | speed p99 | recommended | no-load (nominal) | torque p99 | stall (nominal) |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    joints = [joint for leg in robot.legs.values() for joint in leg.joints]
    for index, joint in enumerate(joints):
        rows.append(
            f"| {joint.name} | {speeds[index]:.2f} rad/s | {joint.max_speed:.3f} "
            f"| {joint.no_load_speed:.2f} | {torques[index]:.3f} N·m | {joint.max_torque:.2f} |"
        )
    return rows
