"""How does a search run? An Optuna study of gait trials, filled batch by batch.

`tune` fills an Optuna study (CMA-ES by default; random search and Kohl & Stone's policy
gradient for comparison) with trials until it holds the number asked for. Each worker asks for
a batch of trials, turns each into a gait (`space.SearchSpace.gait`), scores the batch in one
`mujoco.batch` run (`objective.evaluate`) and tells the study. Where the study lives, and how
workers on one or several machines share it and survive being killed, is `tune.storage`; what
it found is `tune.results`. Stopped at any moment — Ctrl-C, or even SIGKILL — and started again
with the same command, a study continues where it was. The best gait so far is written
(atomically) whenever it improves.
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import optuna

from quadgait import gait as gait_module
from quadgait.engine import BatchEngine
from quadgait.gait import Gait, GaitError
from quadgait.robots import Robot
from quadgait.stopping import Stopped
from quadgait.tune import results
from quadgait.tune import storage as storage_module
from quadgait.tune.objective import OBJECTIVES, Conditions, Score, evaluate
from quadgait.tune.policy_gradient import PolicyGradient
from quadgait.tune.space import SearchSpace

SAMPLERS = ("cmaes", "random", "policy-gradient")

# Optuna flags the heartbeat and stale-trial API as experimental, warns that heartbeats are
# meant for Study.optimize (this study asks and tells, and records its own heartbeats), and
# that CMA-ES's x0 / sigma0 are deprecated (still supported in Optuna 5): none of it is the
# user's business.
warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
warnings.filterwarnings("ignore", message=".*Heartbeat of storage.*", category=UserWarning)
warnings.filterwarnings("ignore", message=r".*`(x0|sigma0)` has been deprecated.*")


@dataclass
class Settings:
    """Everything one search needs (the `quadgait tune` options)."""

    robot: Robot
    space: SearchSpace
    start: Gait
    objective: str = "forward"
    trials: int = 300
    output: Path = Path("best.yaml")
    storage: str | None = None
    study: str | None = None
    seed: int = 0
    sampler: str = "cmaes"
    robots: int = 3
    seconds: float = 4.0
    batch: int = 8
    threads: int = 0
    sigma: float = 0.1
    heartbeat: int = storage_module.HEARTBEAT

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}")
        if self.sampler not in SAMPLERS:
            raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}")
        if self.trials < 1 or self.batch < 1 or self.robots < 1:
            raise ValueError("trials, batch and robots must be at least 1")
        if not 0 < self.sigma <= 1:
            raise ValueError(f"sigma must lie in (0, 1], got {self.sigma!r}")
        if self.heartbeat < 1:
            raise ValueError(f"heartbeat must be at least 1 s, got {self.heartbeat!r}")

    @property
    def storage_url(self) -> str:
        if self.storage:
            return self.storage
        return f"sqlite:///{self.output.with_suffix('.study.db').resolve()}"

    @property
    def study_name(self) -> str:
        return self.study or f"{self.robot.name}-{self.objective}-{self.sampler}"


@dataclass
class Progress:
    """What a worker reports after each batch."""

    done: int
    total: int
    best: float | None
    best_speeds: dict[str, float] = field(default_factory=dict)


def open_study(settings: Settings) -> optuna.Study:
    """Create the study, or load it to continue; fail the trials dead workers left running."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = storage_module.connect(settings.storage_url, heartbeat=settings.heartbeat)
    study = optuna.create_study(
        storage=storage,
        study_name=settings.study_name,
        direction="maximize",
        sampler=_sampler(settings),
        load_if_exists=True,
    )
    for key, value in (("robot", settings.robot.name), ("objective", settings.objective)):
        stored = study.user_attrs.get(key)
        if stored is None:
            study.set_user_attr(key, value)
        elif stored != value:
            raise ValueError(
                f"study {settings.study_name!r} in {settings.storage_url} searches "
                f"{key} {stored!r}, not {value!r}: choose another --study"
            )
    storage_module.fail_orphans(study)
    if not study.get_trials(deepcopy=False):
        # The first trial is the start gait itself: the search then knows where it began.
        study.enqueue_trial(_params(settings.space, settings.space.point(settings.start)))
    return study


def _sampler(settings: Settings) -> optuna.samplers.BaseSampler:
    if settings.sampler == "cmaes":
        x0 = {
            parameter.name: parameter.value(unit)
            for parameter, unit in zip(
                settings.space.parameters, settings.space.point(settings.start), strict=True
            )
        }
        return optuna.samplers.CmaEsSampler(
            x0=x0, sigma0=settings.sigma, seed=settings.seed, warn_independent_sampling=False
        )
    return optuna.samplers.RandomSampler(seed=settings.seed)


def work(
    settings: Settings,
    study: optuna.Study,
    report: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] = lambda: False,
) -> None:
    """Run batches of trials until the study holds `settings.trials` finished ones, or
    `should_stop` says yes (asked between batches and every motion frame within one: a batch
    stopped on the way is dropped, its trials failed)."""
    conditions = Conditions.robust(
        settings.robot, settings.robots, settings.seed, seconds=settings.seconds
    )
    policy = PolicyGradient(len(settings.space.parameters), seed=settings.seed)
    if settings.sampler == "policy-gradient":
        policy.resume(
            settings.space, results.completed(study), settings.space.point(settings.start)
        )
    checker = BatchEngine(settings.robot, [settings.start])
    best = _best_value(study)
    worker = storage_module.worker_name()
    waiting = False
    try:
        while not should_stop():
            storage_module.fail_orphans(study)  # a dead worker's trials: failed by the living
            trials = _ask(settings, study, policy, worker)
            if trials is None:
                break
            if not trials:  # the last trials run in other workers: wait, take over if they die
                if not waiting:
                    print(
                        f"worker {worker}: the study's last trials run in other workers; "
                        "waiting for them (their trials are run again here if they die)",
                        file=sys.stderr,
                    )
                waiting = True
                time.sleep(OTHERS_POLL)
                continue
            waiting = False
            candidates = [_candidate(settings, checker, trial) for trial in trials]
            gaits = [gait for gait, _ in candidates]
            with storage_module.Heartbeat(study, trials, settings.heartbeat):
                scores = evaluate(
                    settings.robot,
                    gaits,
                    settings.objective,
                    conditions,
                    settings.space.swing_contact,
                    settings.space.tilt,
                    settings.threads,
                    [reason for _, reason in candidates],
                    should_stop=should_stop,
                )
            for trial, gait, score in zip(trials, gaits, scores, strict=True):
                _tell(study, trial, gait, score, worker)
            if settings.sampler == "policy-gradient":  # the policy's own points, in order
                own = [i for i, t in enumerate(trials) if t.user_attrs.get("policy")]
                policy.tell(
                    [settings.space.point(gaits[i]) if gaits[i] else None for i in own],
                    [scores[i].value for i in own],
                )
            round_best = max(score.value for score in scores)
            if best is None or round_best > best:
                best = round_best
                save_best(settings, study)  # a search stopped even by SIGKILL keeps its best
            if report is not None:
                report(_progress(settings, study))
    except Stopped:  # asked to stop within a batch: its trials failed, the rest kept
        storage_module.fail_own(study, worker)
    except BaseException:  # an error (or SIGKILL's cousins) at any point: trials failed
        storage_module.fail_own(study, worker)
        raise


OTHERS_POLL = 1.0
"""Seconds between looks at the study while its last trials run in other workers."""


def _ask(
    settings: Settings, study: optuna.Study, policy: PolicyGradient, worker: str
) -> list[optuna.Trial] | None:
    """The next batch of trials for this worker (None: the study is full)."""
    taken = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.RUNNING)
    waiting = (optuna.trial.TrialState.WAITING,)
    count = min(settings.batch, settings.trials - len(study.get_trials(False, states=taken)))
    if count <= 0:
        # Full only while other workers' trials run: if one of them dies, its trials are
        # failed (`fail_orphans`) and this worker runs them again, so the study still ends
        # with `settings.trials` finished ones.
        done = len(study.get_trials(False, states=(optuna.trial.TrialState.COMPLETE,)))
        return [] if done < settings.trials else None
    # Each trial is queued with its worker's name before it is asked, so that it names its
    # worker from the moment it exists: a worker killed at any moment (even while the sampler
    # works) leaves only trials that `fail_orphans` recognises. Trials queued already (the
    # start gait, say) are asked first.
    if settings.sampler == "policy-gradient":
        queued = len(study.get_trials(False, states=waiting))
        for point in policy.ask(max(0, count - queued)):
            storage_module.enqueue(study, _params(settings.space, point), worker, policy=True)
    distributions = _distributions(settings.space)
    trials = []
    for _ in range(count):
        with storage_module.asking(settings.storage_url):  # one worker takes a queued trial
            if settings.sampler != "policy-gradient" and not study.get_trials(
                False, states=waiting
            ):
                storage_module.enqueue(study, {}, worker)  # no fixed values: the sampler's
            trial = study.ask(distributions)
            # At once, so that it names this worker and beats (it may be another worker's
            # queued one): a trial never beaten is failed as an orphan once its grace passed.
            with contextlib.suppress(Exception):
                study._storage.record_heartbeat(trial._trial_id)
            trial.set_user_attr("worker", worker)
        trials.append(trial)
    return storage_module.within_quota(study, trials, settings.trials)


def _distributions(space: SearchSpace) -> dict[str, optuna.distributions.FloatDistribution]:
    return {
        p.name: optuna.distributions.FloatDistribution(p.low, p.high, log=p.log)
        for p in space.parameters
    }


def _params(space: SearchSpace, point: np.ndarray) -> dict[str, float]:
    return {p.name: p.value(float(u)) for p, u in zip(space.parameters, point, strict=True)}


def _candidate(
    settings: Settings, checker: BatchEngine, trial: optuna.Trial
) -> tuple[Gait | None, str]:
    """The trial's gait, or None and why the robot refuses it."""
    point = [
        parameter.unit(trial.params[parameter.name]) for parameter in settings.space.parameters
    ]
    try:
        gait = settings.space.gait(settings.start, point, _gait_name(settings))
        checker.prepare_gaits([gait], provisional=checker.step_limits)
    except GaitError as error:
        return None, str(error).splitlines()[-1].strip()
    return gait, ""


def _gait_name(settings: Settings) -> str:
    return settings.output.stem


def _tell(study: optuna.Study, trial: optuna.Trial, gait: Gait | None, score: Score, worker: str):
    """Store a trial's result. One that another worker failed under this one (it took this
    worker for dead) is left as it is, and said so: the work goes on with the next batch."""
    try:
        _remember(trial, gait, score)
        study.tell(trial, score.value)
    except optuna.exceptions.UpdateFinishedTrialError:
        print(
            f"worker {worker}: trial {trial.number} was failed by another worker while it ran "
            "(it took this one for dead); its result is dropped, the search goes on",
            file=sys.stderr,
        )


def _remember(trial: optuna.Trial, gait: Gait | None, score: Score) -> None:
    trial.set_user_attr("feasible", score.feasible)
    if not score.feasible:
        trial.set_user_attr("reason", score.reason[:500])
        return
    trial.set_user_attr("gait", gait.model_dump(mode="json"))
    for one in score.directions:
        trial.set_user_attr(f"{one.direction}_speed", one.speed)
        trial.set_user_attr(f"{one.direction}_swing_contact", one.swing_contact)
        trial.set_user_attr(f"{one.direction}_upright", one.upright)
        trial.set_user_attr(f"{one.direction}_over_no_load_speed", one.over_no_load_speed)


def _best_value(study: optuna.Study) -> float | None:
    values = [trial.value for trial in results.completed(study) if trial.value is not None]
    return max(values) if values else None


def description(settings: Settings) -> str:
    return (
        f"Found by quadgait tune ({settings.objective}, {settings.sampler}, seed "
        f"{settings.seed}) for {settings.robot.name}; see {settings.output.stem}.report.md."
    )


def save_best(settings: Settings, study: optuna.Study) -> Gait | None:
    """Write the study's best gait to the output file (atomically); return it."""
    gait = results.best_gait(study, settings.output.stem, description(settings))
    if gait is not None:
        gait_module.save(gait, settings.output)
    return gait


def _progress(settings: Settings, study: optuna.Study) -> Progress:
    trial = results.best_trial(study)
    speeds = {}
    if trial is not None:
        speeds = {
            direction: trial.user_attrs.get(f"{direction}_speed", math.nan)
            for direction in OBJECTIVES[settings.objective]
        }
    best = trial.value if trial else None
    return Progress(len(results.completed(study)), settings.trials, best, speeds)


def timestamp() -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S")
