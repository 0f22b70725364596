"""What did a study find? Its finished trials, the best gaits, and how the search went."""

from __future__ import annotations

import numpy as np
import optuna

from quadgait import gait as gait_module
from quadgait.gait import Gait


def completed(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))


def honest_speed(
    trial: optuna.trial.FrozenTrial, directions: tuple[str, ...], swing_contact: float
) -> float | None:
    """The trial's speed along its first direction if every direction walked honestly on the
    search's robots (upright, swing contact within the limit, no joint past its no-load
    speed); None otherwise."""
    attrs = trial.user_attrs
    for direction in directions:
        if not (
            attrs.get(f"{direction}_upright")
            and attrs.get(f"{direction}_swing_contact", 1.0) <= swing_contact
            and attrs.get(f"{direction}_over_no_load_speed", 1.0) == 0
        ):
            return None
    return float(attrs.get(f"{directions[0]}_speed", 0.0))


def best_trial(study: optuna.Study) -> optuna.trial.FrozenTrial | None:
    """The best finished trial with a gait (the highest score)."""
    candidates = [t for t in completed(study) if t.value is not None and "gait" in t.user_attrs]
    return max(candidates, key=lambda t: (t.value, -t.number)) if candidates else None


def best_gait(study: optuna.Study, name: str, description: str) -> Gait | None:
    trial = best_trial(study)
    return None if trial is None else gait_of(trial, name, description)


def gait_of(trial: optuna.trial.FrozenTrial, name: str, description: str) -> Gait:
    """The gait a finished trial walked, named for the output."""
    data = dict(trial.user_attrs["gait"])
    data.update(name=name, description=description)
    return gait_module.parse(data)


def top_trials(study: optuna.Study, count: int) -> list[optuna.trial.FrozenTrial]:
    """The `count` best finished trials with a gait, best first, each gait once."""
    trials = sorted(
        (t for t in completed(study) if t.value is not None and "gait" in t.user_attrs),
        key=lambda t: (-t.value, t.number),
    )
    chosen, seen = [], set()
    for trial in trials:
        key = str(sorted(trial.user_attrs["gait"].items()))
        if key not in seen:
            seen.add(key)
            chosen.append(trial)
        if len(chosen) == count:
            break
    return chosen


def history(study: optuna.Study) -> tuple[np.ndarray, np.ndarray]:
    """Finished trials in the order they were numbered: (numbers, best score so far)."""
    trials = sorted(completed(study), key=lambda t: t.number)
    numbers = np.array([t.number for t in trials])
    values = np.array([t.value for t in trials], dtype=float)
    return numbers, np.maximum.accumulate(values) if len(values) else values


def wall_time(study: optuna.Study) -> float:
    """Seconds from the first trial's start to the last one's end."""
    trials = completed(study)
    if not trials:
        return 0.0
    start = min(t.datetime_start for t in trials if t.datetime_start)
    end = max(t.datetime_complete for t in trials if t.datetime_complete)
    return (end - start).total_seconds()
