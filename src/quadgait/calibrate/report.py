"""How much better is calibrated odometry? The held-out trials' errors, in a table and a figure.

`held_out` measures each kind of held-out motion (straight, sideways, turning, composite)
twice: through plain dead reckoning of the command and through the calibration. `figure`
draws those errors beside the paths of the held-out composite trials that the uncalibrated
odometry misses most: where the body went, where each odometry said it went.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from quadgait.calibrate.trials import KINDS, Errors, Trial, errors
from quadgait.calibration import Calibration

Report = dict[str, dict[str, Errors]]
"""kind -> {"uncalibrated": Errors, "calibrated": Errors}."""


def held_out(trials: Sequence[Trial], calibration: Calibration) -> Report:
    """Each kind's errors through plain dead reckoning and through the calibration."""
    plain = Calibration.identity()
    found: Report = {}
    for kind in KINDS:
        chosen = [trial for trial in trials if trial.kind == kind]
        if chosen:
            found[kind] = {
                "uncalibrated": errors(chosen, plain),
                "calibrated": errors(chosen, calibration),
            }
    return found


def lines(report: Report) -> list[str]:
    """The table in words, one line a kind."""
    rows = [f"{'held out':10s} {'uncalibrated':>22s} {'calibrated':>22s}   trials"]
    for kind, pair in report.items():
        plain, fitted = pair["uncalibrated"], pair["calibrated"]
        rows.append(f"{kind:10s} {_pair(plain):>22s} {_pair(fitted):>22s}   {fitted.trials}")
    return rows


def _pair(found: Errors) -> str:
    return f"{found.position_error_pct:5.1f}%  {found.heading_error_deg_per_m:6.1f}°/m"


def figure(
    report: Report,
    trials: Sequence[Trial],
    calibration: Calibration,
    path: str | Path,
    title: str,
    paths: int = 3,
) -> None:
    """A PNG: position error (% of distance) and heading error (°/m) per kind, uncalibrated
    and calibrated, and the `paths` held-out composite trials plain odometry misses most."""
    plain = Calibration.identity()
    composite = [trial for trial in trials if trial.kind == "composite"]
    worst = sorted(composite, key=lambda t: -t.error(plain)[0] / max(t.distance, 1e-9))[:paths]
    fig, axes = plt.subplots(1, 2 + len(worst), figsize=(4.2 * (2 + len(worst)), 4.0))
    kinds = list(report)
    where = np.arange(len(kinds))
    for axis, key, label in (
        (axes[0], "position_error_pct", "position error, % of distance"),
        (axes[1], "heading_error_deg_per_m", "heading error, ° per metre"),
    ):
        for offset, name, colour in ((-0.2, "uncalibrated", "#bbbbbb"), (0.2, "calibrated", "C0")):
            values = [getattr(report[kind][name], key) for kind in kinds]
            axis.bar(where + offset, values, 0.4, label=name, color=colour)
        axis.set_xticks(where, kinds)
        axis.set_yscale("log")
        axis.yaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1, 2, 5)))
        axis.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        axis.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        axis.set_title(label)
        axis.grid(axis="y", alpha=0.3)
    axes[0].legend()
    for axis, trial in zip(axes[2:], worst, strict=True):
        body = trial.smoothed
        axis.plot(body[:, 0], body[:, 1], "k", lw=1.5, label="body (stride-averaged)")
        for odometry, name, colour in (
            (plain, "command", "#999999"),
            (calibration, "calibrated", "C0"),
        ):
            poses = trial.reckoned(odometry)
            axis.plot(poses[:, 0], poses[:, 1], color=colour, label=name)
        axis.plot(*body[0], "ko", ms=3)
        command = ", ".join(f"{v:.2f}" for v in trial.applied)
        axis.set_title(f"held out: ({command})", fontsize=9)
        axis.set_aspect("equal", adjustable="datalim")
        axis.set_xlabel("x, m")
    if worst:
        axes[2].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
