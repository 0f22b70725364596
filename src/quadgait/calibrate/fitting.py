"""Which calibration model earns its keep? The choice, by cross-validation on the fitting trials.

Every candidate — the affine map, the quadratic one, the affine map with a Gaussian-kernel
correction at a few length scales and ridges — is fitted `FOLDS` times, each time on all the
fitting trials but one fold, and its odometry errors measured on the fold it did not see
(`trials.errors`: position error per distance, heading error per metre). Candidates are
listed simplest first, and the first whose `score` comes within `TOLERANCE` of the least wins:
a richer model must do clearly better, not as well. The held-out trials never take part:
they only report on the winner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadgait import calibration
from quadgait.calibrate.trials import Errors, Trial, errors
from quadgait.calibration import Calibration, CalibrationError

FOLDS = 5
TARGET = (3.0, 2.0)
"""The issue's target for held-out composite motion: position error % of distance, °/m."""
TOLERANCE = 0.02
"""A richer candidate wins only with a score below the simpler one's by more than this share."""


@dataclass(frozen=True)
class Candidate:
    """One model to try: `model` of `calibration.MODELS`, and for the kernel model its length
    scale (a share of the command axes' scales) and ridge."""

    model: str
    length_scale: float = 0.0
    ridge: float = 0.0

    @property
    def label(self) -> str:
        if self.model != "kernel":
            return self.model
        return f"kernel (length scale {self.length_scale:g}, ridge {self.ridge:g})"

    def fit(self, trials: Sequence[Trial], scales: Sequence[float], **about) -> Calibration:
        commands = np.array([trial.applied for trial in trials])
        velocities = np.array([trial.measured for trial in trials])
        if self.model != "kernel":
            return calibration.fit(commands, velocities, self.model, **about)
        return calibration.fit(
            commands,
            velocities,
            "kernel",
            length_scale=self.length_scale,
            ridge=self.ridge,
            scales=tuple(float(s) for s in scales),
            **about,
        )


CANDIDATES: tuple[Candidate, ...] = (
    Candidate("affine"),
    Candidate("quadratic"),
    *(
        Candidate("kernel", length_scale, ridge)
        for length_scale in (0.2, 0.3, 0.5, 0.8)
        for ridge in (1e-3, 1e-2, 1e-1)
    ),
)
"""Simplest first. Length scales (shares of the axes' largest commands) and ridges around those
that did best by hand on ers210-trot (0.2-0.5, 1e-3-1e-1), widened to 0.8."""


def score(found: Errors) -> float:
    """Position and heading error, each as a share of its `TARGET`, summed: neither unit
    outweighs the other."""
    return found.position_error_pct / TARGET[0] + found.heading_error_deg_per_m / TARGET[1]


def cross_validate(
    trials: Sequence[Trial], candidate: Candidate, scales: Sequence[float], folds: int = FOLDS
) -> Errors | None:
    """The candidate's odometry errors on each fold, fitted on the others (None: too few
    trials for it)."""
    folds = min(folds, len(trials))
    fitted: list[Calibration | None] = [None] * len(trials)
    for fold in range(folds):
        training = [trial for index, trial in enumerate(trials) if index % folds != fold]
        try:
            fold_calibration = candidate.fit(training, scales)
        except CalibrationError:  # fewer trials than the model has terms
            return None
        for index in range(fold, len(trials), folds):
            fitted[index] = fold_calibration
    return errors(trials, fitted)


@dataclass(frozen=True)
class Choice:
    """The winner fitted on all the fitting trials, its label, and every candidate's
    cross-validated errors (None where it could not be fitted)."""

    calibration: Calibration
    label: str
    cross_validated: dict[str, Errors | None]


def choose(
    trials: Sequence[Trial],
    scales: Sequence[float],
    candidates: Sequence[Candidate] = CANDIDATES,
    folds: int = FOLDS,
    **about,
) -> Choice:
    """Cross-validate every candidate on the fitting trials; the best, fitted on them all.
    `about`: the calibration's provenance fields."""
    if len(trials) < 2:
        raise CalibrationError(f"cross-validation needs 2 trials or more, got {len(trials)}")
    found = {c.label: cross_validate(trials, c, scales, folds) for c in candidates}
    scores = {label: score(errors) for label, errors in found.items() if errors is not None}
    if not scores:
        raise CalibrationError(f"{len(trials)} trials are too few for any model", "trials")
    least = min(scores.values())
    best = next(c for c in candidates if scores.get(c.label, math.inf) <= least * (1 + TOLERANCE))
    return Choice(best.fit(trials, scales, **about), best.label, found)
