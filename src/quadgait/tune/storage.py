"""Where does a study live, and who works on it? Storage, workers, orphaned trials, the quota.

A study lives in an Optuna storage: SQLite by default, any URL Optuna takes (PostgreSQL) for
workers on several machines. Each trial names its worker (host:pid) from the moment it exists,
so that the trials a dead worker left running can be recognised and failed (`fail_orphans`),
and workers racing for the last trials agree on which fit in the study (`within_quota`).
"""

from __future__ import annotations

import bisect
import contextlib
import datetime
import fcntl
import os
import random
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import optuna
import sqlalchemy.engine
import sqlalchemy.exc

HOST = socket.gethostname()


def worker_name() -> str:
    """This process, as trials name their worker."""
    return f"{HOST}:{os.getpid()}"


HEARTBEAT = 60
"""Seconds between a worker's heartbeats for its running trials (`quadgait tune --heartbeat`)."""
GRACE = 5
"""A running trial whose heartbeat is older than GRACE heartbeats is its dead worker's."""


def connect(url: str, attempts: int = 5, heartbeat: int = HEARTBEAT) -> optuna.storages.RDBStorage:
    """The study's storage. Workers that start together on a fresh database race to create
    Optuna's tables (PostgreSQL: "duplicate key value violates unique constraint
    pg_type_typname_nsp_index"; SQLite: "table ... already exists", "database is locked");
    the loser's transaction is rolled back, and it tries again and finds them made."""
    for attempt in range(attempts):
        try:
            return optuna.storages.RDBStorage(
                url, heartbeat_interval=heartbeat, grace_period=GRACE * heartbeat
            )
        except (
            sqlalchemy.exc.IntegrityError,
            sqlalchemy.exc.ProgrammingError,
            sqlalchemy.exc.OperationalError,
        ):
            if attempt == attempts - 1:
                raise
            time.sleep(0.2 + 0.3 * random.random())
    raise AssertionError("not reached")


class Heartbeat:
    """Within `with Heartbeat(study, trials):`, a thread records the trials' heartbeats every
    `interval` seconds, so that however long their batch runs, no other worker takes them for
    a dead worker's. Only a worker that is gone (killed, its machine off) stops beating."""

    def __init__(self, study: optuna.Study, trials, interval: float) -> None:
        self.study, self.interval = study, interval
        self.ids = [trial._trial_id for trial in trials]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="trial-heartbeat", daemon=True)

    def __enter__(self) -> Heartbeat:
        self._record()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def _beat(self) -> None:
        while not self._stop.wait(self.interval):
            self._record()

    def _record(self) -> None:
        for trial_id in self.ids:
            # a trial failed under it (or a busy database for a moment): the next beat will do
            with contextlib.suppress(Exception):
                self.study._storage.record_heartbeat(trial_id)


def fail_orphans(study: optuna.Study) -> int:
    """Mark failed the running (or queued) trials whose worker is gone: a process of this
    machine that no longer lives, or (any machine) one whose heartbeat stopped (for GRACE
    heartbeats: a worker beats for its trials while they run, `Heartbeat`), or one that died
    between asking a trial and its first heartbeat. Every worker calls this before each
    batch. Returns how many."""
    failed = 0
    with contextlib.suppress(Exception):
        failed += len(optuna.storages.fail_stale_trials(study) or [])
    states = (optuna.trial.TrialState.RUNNING, optuna.trial.TrialState.WAITING)
    unbeaten = _never_beaten(study)
    for trial in study.get_trials(deepcopy=False, states=states):
        host, _, pid = str(trial.user_attrs.get("worker", "")).rpartition(":")
        if (host == HOST and pid.isdigit() and not _alive(int(pid))) or (
            trial._trial_id in unbeaten
        ):
            fail(study, trial)
            failed += 1
    return failed


def _never_beaten(study: optuna.Study) -> set[int]:
    """The running trials that never had a heartbeat though they started more than a grace
    ago. A worker records a trial's first heartbeat as soon as it has asked for it; one killed
    in between leaves a trial that Optuna's stale check never sees (it looks only at trials
    with a heartbeat), and that may even name a living worker (a trial queued by one worker
    can be asked by another, who renames it). Without this, such a trial would count as
    running forever, and the workers would wait for it to the end of time."""
    storage = getattr(study._storage, "_backend", study._storage)  # Optuna caches RDBStorage
    grace = getattr(storage, "grace_period", None)
    if not isinstance(storage, optuna.storages.RDBStorage) or not grace:
        return set()
    # Optuna's own tables: its heartbeats have no public API
    from optuna.storages._rdb import models
    from optuna.storages._rdb.storage import _create_scoped_session

    beaten: set[int] | None = None
    with contextlib.suppress(Exception), _create_scoped_session(storage.scoped_session) as session:
        beaten = {
            trial_id
            for (trial_id,) in session.query(models.TrialHeartbeatModel.trial_id)
            .join(models.TrialModel)
            .filter(models.TrialModel.study_id == study._study_id)
        }
    if beaten is None:  # a busy database: the next look will do
        return set()
    started_before = datetime.datetime.now() - datetime.timedelta(seconds=grace)
    return {
        trial._trial_id
        for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))
        if trial._trial_id not in beaten
        and trial.datetime_start is not None
        and trial.datetime_start < started_before
    }


def _alive(pid: int) -> bool:
    """Whether process `pid` of this machine still runs (a killed one that its parent has not
    yet reaped, a zombie, runs no more)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    with contextlib.suppress(OSError, IndexError):
        # /proc/PID/stat: "pid (name) state ...", the name may hold spaces and parentheses
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat[stat.rindex(")") + 2] != "Z"
    return True


@contextlib.contextmanager
def asking(url: str) -> Iterator[None]:
    """Within `with asking(url):` no other worker of this SQLite study asks trials: on SQLite
    Optuna's pop of a queued trial is no transaction (its SELECT ... FOR UPDATE locks nothing
    there), so two workers asking at once could both take the same queued trial and both run
    it (two processes each queueing and asking 60 trials took 3 alike; the second to finish
    found it finished). A lock file beside the database serialises the asks of the workers of
    one machine, which are all that SQLite serves; PostgreSQL's row lock needs none."""
    database = sqlalchemy.engine.make_url(url)
    if database.get_backend_name() != "sqlite" or database.database in (None, "", ":memory:"):
        yield
        return
    with open(f"{database.database}.asking.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def enqueue(
    study: optuna.Study, params: dict[str, float], worker: str, policy: bool = False
) -> None:
    attrs = {"worker": worker, "policy": True} if policy else {"worker": worker}
    study.enqueue_trial(params, user_attrs=attrs, skip_if_exists=False)


def fail_own(study: optuna.Study, worker: str) -> None:
    """Fail the unfinished trials of this worker (it is stopping): running or still queued."""
    states = (optuna.trial.TrialState.RUNNING, optuna.trial.TrialState.WAITING)
    for trial in study.get_trials(deepcopy=False, states=states):
        if trial.user_attrs.get("worker") == worker:
            with contextlib.suppress(Exception):
                fail(study, trial)


def fail(study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
    if trial.state == optuna.trial.TrialState.RUNNING:
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL, skip_if_finished=True)
    else:  # queued, never asked: `tell` takes running trials only
        study._storage.set_trial_state_values(trial._trial_id, optuna.trial.TrialState.FAIL)


def within_quota(study: optuna.Study, trials: list[optuna.Trial], quota: int) -> list:
    """The trials asked that fit in the study's `quota`; the others are failed at once.

    Workers that count the trials taken at the same moment would together ask for more than
    the study wants. The storage numbers trials one at a time (under a lock on the study), so
    a trial is within the quota when fewer than `quota` earlier-numbered trials are finished
    or running: then every worker agrees, and the study ends with exactly `quota` trials.
    """
    earlier = study.get_trials(
        deepcopy=False,
        states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.RUNNING),
    )
    numbers = sorted(trial.number for trial in earlier)
    kept = []
    for trial in trials:
        if bisect.bisect_left(numbers, trial.number) < quota:
            kept.append(trial)
        else:
            trial.set_user_attr("reason", "over the study's trial count (another worker)")
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
    return kept
