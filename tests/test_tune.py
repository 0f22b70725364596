"""`quadgait tune`: search spaces, the study it fills, and how it stops and resumes.

Every search here is tiny (one robot, 1.5 simulated seconds, two trials a batch, no
verification, the search's best taken as it is unless a test is about the finalists): these
tests say what the tuner promises, not how good its gaits are.
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import optuna
import pytest
import yaml

from quadgait import gait, robots
from quadgait.cli import main
from quadgait.measure import WalkResult
from quadgait.sim.conditions import ROBUST_CONDITIONS
from quadgait.sim.model import Variation
from quadgait.tune import space, storage
from quadgait.tune.objective import Conditions
from quadgait.tune.policy_gradient import PolicyGradient

FAST = ["--batch", "2", "--robots", "1", "--seconds", "1.5", "--no-verify", "--finalists", "1"]
"""Options that make a search small enough for a test (a later `--finalists` wins)."""
STUDY = "ers210-forward-cmaes"
"""The default study name: ROBOT-OBJECTIVE-SAMPLER."""
COMPLETE = optuna.trial.TrialState.COMPLETE
RUNNING = optuna.trial.TrialState.RUNNING
FAIL = optuna.trial.TrialState.FAIL
WAITING = optuna.trial.TrialState.WAITING


@pytest.fixture(scope="module")
def ers210():
    return robots.load("ers210")


def tune_command(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "quadgait", "tune", "--quiet", *arguments]


def sqlite(output: Path) -> str:
    return f"sqlite:///{output.with_suffix('.study.db').resolve()}"


def trials(storage: str, study: str = STUDY, states=None) -> list[optuna.trial.FrozenTrial]:
    return optuna.load_study(study_name=study, storage=storage).get_trials(states=states)


def polled(output: Path, states) -> int:
    """How many trials of the study beside `output` are in `states` now, read while a worker
    writes it: 0 until the worker has made the file and the study (the reader makes nothing)."""
    if not output.with_suffix(".study.db").exists():
        return 0
    storage = None
    try:
        storage = optuna.storages.RDBStorage(
            sqlite(output), skip_table_creation=True, skip_compatibility_check=True
        )
        return len(optuna.load_study(study_name=STUDY, storage=storage).get_trials(states=states))
    except Exception:  # not made yet, or busy ("database is locked")
        return 0
    finally:
        if storage is not None:
            storage.engine.dispose()


def wait_for(process: subprocess.Popen, ready, timeout: float = 120.0) -> None:
    """Poll until `ready()` holds; fail (and stop the process) if it exits or times out first
    (a liveness deadline, for a loaded machine)."""
    deadline = time.monotonic() + timeout
    while not ready():
        if process.poll() is not None:
            _, err = process.communicate()
            pytest.fail(f"tune exited ({process.returncode}) too early:\n{err}")
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail("tune made no progress in time")
        time.sleep(0.05)


optuna.logging.set_verbosity(optuna.logging.WARNING)


# --- search spaces -------------------------------------------------------------------------


def test_the_shipped_ers210_space_loads_and_stays_inside_the_robots_ranges(ers210):
    shipped = space.shipped(ers210)
    assert shipped.robot == "ers210"
    assert {"front_height", "back_height", "power_ratio", "period", "front_foot.x"} <= set(
        shipped.names
    )
    low, high = ers210.gait_limits.height
    for parameter in shipped.parameters:
        assert parameter.low < parameter.high
        if parameter.name in {"front_height", "back_height"}:
            assert low <= parameter.low and parameter.high <= high
    assert shipped.fixed["stroke"] == "trapezoid"
    assert shipped.swing_contact == 1.0  # no share rule: the robust set's floors judge


BROKEN = [
    pytest.param({"front_height": [0.040, 0.150]}, "front_height", "allowed range", id="FH<50mm"),
    pytest.param({"FH": [0.080, 0.200]}, "front_height", "allowed range", id="symbol FH>150mm"),
    pytest.param({"knee_angle": [0.0, 1.0]}, "knee_angle", "not a searchable", id="unknown"),
    pytest.param({"power_ratio": [0.6, 0.4]}, "power_ratio", "must be below", id="low>high"),
    pytest.param({"power_ratio": [0.5, 0.5]}, "power_ratio", "must be below", id="low=high"),
    pytest.param({"period": ["fast", 0.5]}, "period", "numbers", id="not a number"),
    pytest.param({"period": {"low": 0.2}}, "period", "numbers", id="no high"),
    pytest.param({"front_foot": [0.0, 0.1]}, "front_foot", "by coordinate", id="whole foot"),
]


@pytest.mark.parametrize(("parameters", "field", "message"), BROKEN)
def test_a_broken_space_file_is_a_space_error_naming_the_field(
    tmp_path, ers210, parameters, field, message
):
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump({"robot": "ers210", "parameters": parameters}))
    with pytest.raises(space.SpaceError) as raised:
        space.load(path, ers210)
    assert raised.value.field == field
    assert str(path) in str(raised.value) and message in str(raised.value)


def test_a_space_with_an_unknown_entry_or_for_another_robot_is_refused(ers210):
    with pytest.raises(space.SpaceError) as raised:
        space.parse({"parameters": {"period": [0.2, 0.5]}, "budget": 10}, ers210)
    assert raised.value.field == "budget"
    with pytest.raises(space.SpaceError) as raised:
        space.parse({"robot": "go1", "parameters": {"period": [0.2, 0.5]}}, ers210)
    assert raised.value.field == "robot"


def test_the_cli_reports_a_broken_space_as_one_clear_error(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump({"parameters": {"back_height": [0.10, 0.30]}}))
    status = main(["tune", "--space", str(path), "-o", str(tmp_path / "best.yaml")])
    assert status == 2
    assert "back_height" in capsys.readouterr().err
    assert not (tmp_path / "best.study.db").exists()


def test_each_robot_of_a_search_walks_uneven_floors_of_its_own(ers210):
    # One floor set for every robot let a search fit it: the gait tuned so walked 225 mm/s
    # forward on its floors and 191-223 mm/s on four other sets (issue 19).
    conditions = Conditions.robust(ers210, robots=3, seed=4)
    count = len(ROBUST_CONDITIONS)
    for number, condition in enumerate(ROBUST_CONDITIONS):
        floors = [conditions.variations[robot * count + number].floor for robot in range(3)]
        if condition.floor == "flat":
            assert floors == [None] * 3
            continue
        # The nominal robot's are those of `quadgait walk --robust --seed 4`...
        assert floors[0] == condition.variation(ers210, Variation(), 4 * count + number).floor
        # ... and each varied robot's floor of this kind is another.
        assert floors[0] != floors[1] != floors[2] != floors[0]
        assert {floor.kind for floor in floors} == {condition.floor}


def test_a_refused_gait_scores_below_every_gait_the_robot_takes_even_one_that_falls(ers210):
    # It scored -1, above feasible gaits that fall (-3.8 and lower): a search from the paper's
    # trot drifted into refused gaits, 180 of its 250 trials.
    from quadgait.tune.objective import INFEASIBLE, LEAST, evaluate

    gallop = gait.resolve("gallop", ers210)  # beyond the ERS-210's motors: it falls
    conditions = Conditions.robust(ers210, 1, seed=0, seconds=2.0)
    refused, falling = evaluate(ers210, [None, gallop], "forward", conditions,
                                reasons=["refused here"])  # fmt: skip
    assert not refused.feasible and refused.value == INFEASIBLE
    assert falling.feasible and not falling.directions[0].upright
    assert refused.value < LEAST <= falling.value < -1.0


def _run(vx=0.0, vy=0.0, wz=0.0, applied_wz=0.0, fell=False) -> WalkResult:
    """One run's measurement with only its speeds, commanded turn and fall set."""
    zeros = [0.0] * 12
    return WalkResult(
        vx=vx, vy=vy, wz=wz, distance=1.0, heading_drift=wz - applied_wz, roll_rms=0.0,
        roll_max=0.0, pitch_rms=0.0, pitch_max=0.0, fell=fell, fell_at=None, slip=0.0,
        sinking=0.0, joint_speed_p99=zeros, joint_speed_limit=zeros, joint_speed_over_limit=0.0,
        torque_p99=zeros, torque_limit=zeros, swing_contact=0.0, swing_load=0.0,
        over_no_load_speed=0.0, over_stall_torque=0.0, commanded=[0.0, 0.0, applied_wz],
        applied=[0.0, 0.0, applied_wz], seconds=8.0, settle=1.0, timestep=0.002,
        floor_friction=0.9,
    )  # fmt: skip


def test_a_run_that_fell_counts_no_progress_and_backward_if_it_went_backward():
    from quadgait.tune.objective import progress

    assert progress(_run(vx=0.2), "forward", 0.15) == 0.15  # stood: what it made good
    assert progress(_run(vx=0.2, fell=True), "forward", 0.15) == 0.0
    assert progress(_run(vx=-0.05, fell=True), "forward", 0.15) == -0.05
    assert progress(_run(vx=0.2), "forward", 0.15, stood=False) == 0.0  # tilted too far
    assert progress(_run(vy=-0.1, fell=True), "sideways", 0.1) == 0.0  # sideways is right


def test_a_translation_that_drifts_across_makes_good_its_speed_less_the_drift():
    # A Go1 trot tuned with only the turn charged walked 0.50 m/s sideways and 0.23 m/s
    # backward with it, and its turn in place 0.22 m/s backward: the objective counted 0.50.
    from quadgait.tune.objective import _direction_score, drift, made_good

    astray = _run(vx=-0.23, vy=-0.5)
    assert drift(astray, "sideways") == pytest.approx(0.23)
    assert made_good(astray, "sideways") == pytest.approx(0.5 - 0.23)
    assert made_good(_run(vx=1.1, vy=0.2), "forward") == pytest.approx(0.9)
    assert made_good(_run(vx=-1.4, vy=-0.1), "backward") == pytest.approx(1.3)
    # Turning is judged by its rate alone; a straight walk loses nothing.
    assert drift(_run(vx=-0.22, wz=-1.0), "turn") == 0.0
    assert made_good(_run(vx=-0.22, wz=-1.0), "turn") == pytest.approx(1.0)
    assert made_good(_run(vy=-0.17), "sideways") == pytest.approx(0.17)
    score = _direction_score("sideways", np.array([0.0, -0.5, 0.0]), [astray, _run(vy=-0.5)],
                             np.radians(15), 0.2)  # fmt: skip
    assert score.speed == pytest.approx(0.27, abs=1e-5) and score.drift == pytest.approx(0.23)


def test_a_translation_that_turns_uncommanded_makes_good_only_what_ends_where_it_was_sent():
    # A sideways run of the shipped ers210-trot walked 0.172 m/s turning -0.276 rad/s, its
    # heading 1.9 rad off after 7 s: the objective counted all of its speed.
    from quadgait.tune.objective import _direction_score, made_good, turn_per_metre

    straight, turning = _run(vy=-0.17), _run(vy=-0.158, wz=-0.276)
    assert made_good(straight, "sideways") == pytest.approx(0.17)
    angle = 0.276 / 0.158  # rad a metre
    assert turn_per_metre(turning, "sideways") == pytest.approx(angle)
    assert made_good(turning, "sideways") == pytest.approx(0.158 * np.sin(angle) / angle)
    assert made_good(turning, "sideways") < 0.6 * 0.158
    # A turn that was commanded is no loss, and turning itself is judged by its rate alone.
    curve = _run(vx=0.2, wz=0.3, applied_wz=0.3)
    assert made_good(curve, "forward") == pytest.approx(0.2)
    assert made_good(_run(wz=-2.0), "turn") == pytest.approx(2.0)
    # Past half a turn a metre the body ends nowhere along where it was sent.
    assert made_good(_run(vx=0.1, wz=0.4), "forward") == 0.0
    score = _direction_score("sideways", np.array([0.0, -0.2, 0.0]), [straight, turning],
                             np.radians(15), 0.2)  # fmt: skip
    assert score.speed == pytest.approx(made_good(turning, "sideways"), abs=1e-5)
    assert score.turn_per_metre == pytest.approx(angle, abs=1e-4)
    # A fallen run is still no progress, whatever it made good before.
    fallen = _direction_score("sideways", np.array([0.0, -0.2, 0.0]), [_run(vy=-0.1, fell=True)],
                              np.radians(15), 0.2)  # fmt: skip
    assert fallen.speed == 0.0 and not fallen.upright


def test_the_verification_table_says_what_a_translation_turned_on_the_way(ers210, tmp_path):
    from quadgait.tune.objective import Score, _direction_score
    from quadgait.tune.report import Verification, _markdown

    sideways = _direction_score("sideways", np.array([0.0, -0.2, 0.0]),
                                [_run(vy=-0.158, wz=-0.276)], np.radians(15), 0.2)  # fmt: skip
    turning = _direction_score("turn", np.array([0.0, 0.0, -2.2]), [_run(wz=-2.0)],
                               np.radians(15), 2.2)  # fmt: skip
    summary = {"command": "quadgait tune", "date": "2026-12-24", "trials": 1, "sampler": "cmaes",
               "seed": 0, "wall_seconds": 1.0, "best_trial": 0, "best_value": 0.5}  # fmt: skip
    verification = Verification(Score(0.5, [sideways, turning]), 6, 4.0, 0, 1.0)
    text = _markdown(tmp_path / "g.yaml", ers210, gait.resolve("ers210-trot", ers210), "omni",
                     summary, verification)  # fmt: skip
    rows = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert "turned per metre" in rows["| direction"] and "drifted across" in rows["| direction"]
    assert rows["| sideways"].endswith(f"| {np.degrees(0.276 / 0.158):.0f}°/m | 0.000 m/s |")
    assert rows["| turn"].endswith("| — | — |")
    assert f"**{sideways.speed:.3f} m/s**" in rows["| sideways"]  # made good: 0.089, not 0.158
    # The joint table's limits are the robot file's; the varied robots are judged on their own.
    assert "stall (nominal)" in rows["| joint"] and "judged against its own servos" in text


def test_a_gait_and_its_point_in_the_unit_cube_round_trip(ers210):
    shipped = space.shipped(ers210)
    start = gait.resolve("ers210-trot", ers210)
    rng = np.random.default_rng(1)
    for _ in range(5):
        point = rng.uniform(0.0, 1.0, len(shipped.parameters))
        candidate = shipped.gait(start, point, "candidate")
        np.testing.assert_allclose(shipped.point(candidate), point, atol=1e-3)
        assert candidate.name == "candidate"
        assert candidate.stroke == "trapezoid" and candidate.left_right_phase == 0.5
        assert candidate.description == start.description  # not searched: the start's
    # the cube's corners are the bounds, and a gait outside them lies on the cube's surface
    corner = shipped.gait(start, np.ones(len(shipped.parameters)), "corner")
    by_name = {p.name: p for p in shipped.parameters}
    assert corner.front_height == pytest.approx(by_name["front_height"].high)
    assert corner.front_foot[0] == pytest.approx(by_name["front_foot.x"].high)
    assert corner.period == pytest.approx(by_name["period"].high)
    assert np.all((shipped.point(start) >= 0) & (shipped.point(start) <= 1))


# --- the command, its files and its study ---------------------------------------------------


def test_tune_writes_the_best_gait_a_report_and_a_study_that_the_same_command_continues(
    tmp_path, capsys
):
    output = tmp_path / "out" / "best.yaml"
    command = ["tune", "--quiet", *FAST, "-o", str(output)]
    assert main([*command, "--trials", "2"]) == 0
    best = gait.load(output, robots.load("ers210"))
    assert best.name == "best"
    for suffix in ("report.md", "report.png", "report.json"):
        assert (output.parent / f"best.{suffix}").stat().st_size > 0
    report = json.loads((output.parent / "best.report.json").read_text())
    assert report["trials"] == 2 and report["verification"] is None
    assert report["gait"]["name"] == "best"
    assert "Not verified" in (output.parent / "best.report.md").read_text()
    assert (output.parent / "best.study.db").exists()
    assert len(trials(sqlite(output), states=(COMPLETE,))) == 2
    capsys.readouterr()

    assert main([*command, "--trials", "3"]) == 0
    assert "2 of 3 trials done" in capsys.readouterr().err
    finished = trials(sqlite(output))
    assert [t.number for t in finished] == list(range(3))
    assert all(t.state == COMPLETE for t in finished)
    assert json.loads((output.parent / "best.report.json").read_text())["trials"] == 3


def start_tune(output: Path) -> subprocess.Popen:
    """A 40-trial search in its own process, to be stopped on the way."""
    return subprocess.Popen(
        tune_command(*FAST, "--trials", "40", "-o", str(output)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_a_study_killed_by_sigkill_resumes_without_losing_a_finished_trial(tmp_path):
    output = tmp_path / "best.yaml"
    storage = sqlite(output)
    worker = start_tune(output)
    try:
        # kill it in the middle of a batch: some trials finished, some running
        wait_for(
            worker,
            lambda: polled(output, (COMPLETE,)) >= 2 and polled(output, (RUNNING,)) >= 1,
        )
        os.kill(worker.pid, signal.SIGKILL)
        worker.wait(timeout=30)
    finally:
        if worker.poll() is None:
            worker.kill()
        worker.communicate()
    assert worker.returncode == -signal.SIGKILL
    finished = {t.number: t.value for t in trials(storage, states=(COMPLETE,))}
    orphans = {t.number for t in trials(storage, states=(RUNNING, WAITING))}
    assert len(finished) >= 2 and orphans, "the kill landed between batches"
    # every trial names its worker from the moment it exists (queued with it, then asked)
    assert all(t.user_attrs["worker"].endswith(f":{worker.pid}") for t in trials(storage))

    wanted = len(finished) + 2
    again = subprocess.run(
        tune_command(*FAST, "--trials", str(wanted), "-o", str(output)),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert again.returncode == 0, again.stderr
    after = trials(storage)
    values = {t.number: t.value for t in after if t.state == COMPLETE}
    assert {n: values.get(n) for n in finished} == finished  # every finished trial kept
    assert {t.number for t in after if t.state == FAIL} == orphans  # the dead worker's: failed
    assert len(values) == wanted
    assert not any(t.state in (RUNNING, WAITING) for t in after)
    assert gait.load(output).name == "best"


class Tune:
    """`quadgait tune` in its own process, its stderr read line by line as it comes."""

    def __init__(self, output: Path, *arguments: str) -> None:
        self.output = output
        self.process = subprocess.Popen(
            [sys.executable, "-m", "quadgait", "tune", "--quiet", *arguments, "-o", str(output)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.process.stderr:
            self.lines.append(line)

    @property
    def err(self) -> str:
        return "".join(self.lines)

    def signal(self, number: int = signal.SIGINT) -> None:
        assert self.process.poll() is None, f"tune had already ended:\n{self.err}"
        self.process.send_signal(number)

    def finish(self, timeout: float = 120) -> tuple[int, float]:
        """Its exit status, and how long after this call it came."""
        started = time.monotonic()
        try:
            self.process.wait(timeout=timeout)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()
        self._reader.join(timeout=5)
        return self.process.returncode, time.monotonic() - started


def handles(pid: int, number: int) -> bool:
    """Whether process `pid` has a handler of its own for signal `number` (Linux's /proc)."""
    status = Path(f"/proc/{pid}/status")
    try:
        caught = next(line for line in status.read_text().splitlines() if line.startswith("SigCgt"))
    except (FileNotFoundError, StopIteration):
        return False
    return bool(int(caught.split()[1], 16) >> (number - 1) & 1)


def said(tune: Tune, text: str):
    return lambda: text in tune.err


# The moments of a run at which a stop is asked: (what it waits for, the options of the run).
STOP_MOMENTS = {
    # while Python imports quadgait, optuna, mujoco (before any handler of the command's own)
    "while importing": (None, ["--trials", "40"]),
    "before the first trial": ("trials done", ["--trials", "40"]),
    "mid-batch": ("mid-batch", ["--trials", "40"]),
    "during the finalists": ("walking the 2 best trials", ["--trials", "2", "--finalists", "2"]),
    "during the verification": ("verifying on fresh", ["--trials", "2", "--finalists", "1"]),
}


@pytest.mark.parametrize("moment", STOP_MOMENTS)
def test_ctrl_c_at_any_moment_stops_with_status_130_and_leaves_a_readable_study(tmp_path, moment):
    output = tmp_path / "best.yaml"
    marker, options = STOP_MOMENTS[moment]
    verify = [] if moment == "during the verification" else ["--no-verify"]
    fast = [option for option in FAST if option != "--no-verify"]
    tune = Tune(output, *fast, *verify, *options)
    if marker is None:
        # Once the command holds signals (`stopping.catch_early`, its SIGTERM handler seen in
        # /proc), not after a fixed delay: on a loaded machine Python may not be there yet,
        # and a SIGINT before it is Python's own KeyboardInterrupt, not the command's.
        wait_for(tune.process, lambda: handles(tune.process.pid, signal.SIGTERM))
    elif marker == "mid-batch":
        wait_for(
            tune.process,
            lambda: polled(output, (COMPLETE,)) >= 1 and polled(output, (RUNNING,)) >= 1,
        )
    else:
        wait_for(tune.process, said(tune, marker))
    tune.signal()
    # A tune that goes on after the signal runs its 40 trials and ends 0, or is killed at the
    # deadline (not 130): the status says it stopped; how fast it wound down is the machine's.
    status, _ = tune.finish()
    assert status == 130, tune.err
    assert "SIGINT: stopping" in tune.err and "Ctrl-C again aborts" in tune.err
    assert "Traceback" not in tune.err and "Exception ignored" not in tune.err
    if moment == "while importing":
        return  # it may have stopped before it made the study
    finished = trials(sqlite(output))  # readable; no trial left running, none of a worker's
    # queued (the start gait, queued with the study and no worker's yet, waits for the next run)
    assert not [t for t in finished if t.state == RUNNING]
    assert not [t for t in finished if t.state == WAITING and "worker" in t.user_attrs]
    if moment == "before the first trial":
        assert "no trial finished" in tune.err
        return
    assert gait.load(output).name == "best"
    report = json.loads(output.with_suffix(".report.json").read_text())
    assert report["interrupted"] is True
    assert 1 <= report["trials"] < 40
    assert "Stopped early" in output.with_suffix(".report.md").read_text()
    assert report["verification"] is None and not report["finalists"]
    if moment == "during the finalists":
        assert "finalists' runs stopped" in tune.err


def test_sigterm_stops_tune_as_ctrl_c_does_and_a_second_signal_aborts_at_once(tmp_path):
    output = tmp_path / "best.yaml"
    tune = Tune(output, *FAST, "--trials", "40")
    wait_for(tune.process, lambda: polled(output, (COMPLETE,)) >= 1)
    tune.signal(signal.SIGTERM)
    wait_for(tune.process, said(tune, "SIGTERM: stopping"))
    tune.signal(signal.SIGINT)
    status, _ = tune.finish()
    assert status == 130
    assert "SIGINT again: aborting now" in tune.err
    trials(sqlite(output))  # the study is still readable


def test_ctrl_c_stops_every_worker_of_tune_jobs(tmp_path):
    """The terminal sends Ctrl-C to the whole process group; here only the first worker gets
    it, and it stops the second (SIGTERM): both end, nothing is left running."""
    output = tmp_path / "best.yaml"
    tune = Tune(output, *FAST, "--jobs", "2", "--trials", "60")
    wait_for(tune.process, lambda: polled(output, (COMPLETE,)) >= 3, timeout=120)
    # (A trial just asked may not carry its worker's name yet: a fresh-clone run read one.)
    workers = {t.user_attrs["worker"] for t in trials(sqlite(output)) if "worker" in t.user_attrs}
    tune.signal()
    status, _ = tune.finish()
    assert status == 130, tune.err
    for worker in workers:
        pid = int(worker.rpartition(":")[2])
        with contextlib.suppress(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)
        assert not storage._alive(pid) or pid == tune.process.pid, f"worker {pid} lives on"
    assert not trials(sqlite(output), states=(RUNNING, WAITING))


def test_a_helper_worker_stops_when_its_command_is_killed(tmp_path):
    """SIGKILLed (the kernel's answer to a run the machine's memory cannot hold), `tune --jobs
    2` left its helper walking the study alone; it now sees its command gone and stops."""
    output = tmp_path / "best.yaml"
    tune = Tune(output, *FAST, "--jobs", "2", "--trials", "60")
    own = f":{tune.process.pid}"

    def helpers() -> set[int]:
        if not polled(output, (RUNNING, COMPLETE)):  # no study yet, or busy
            return set()
        with contextlib.suppress(Exception):  # busy ("database is locked")
            named = {t.user_attrs.get("worker", "") for t in trials(sqlite(output))}
            return {int(n.rpartition(":")[2]) for n in named if n and not n.endswith(own)}
        return set()

    wait_for(tune.process, lambda: bool(helpers()), timeout=120)
    (helper,) = helpers()
    tune.process.kill()
    tune.process.wait(timeout=30)
    deadline = time.monotonic() + 120  # its batch is dropped within a motion frame
    while storage._alive(helper) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not storage._alive(helper), f"helper {helper} walks on without its command"
    tune._reader.join(timeout=10)  # the helper held the stderr pipe's last open end
    assert f"worker {helper}: the command that started it (pid {tune.process.pid}) is gone" in (
        tune.err
    )
    # It left no trial running in its name.
    assert not [t for t in trials(sqlite(output), states=(RUNNING,))
                if t.user_attrs.get("worker", "").endswith(f":{helper}")]  # fmt: skip


# --- samplers -------------------------------------------------------------------------------


def test_the_policy_gradient_climbs_a_concave_function_in_the_unit_cube():
    optimum = np.array([0.7, 0.7, 0.7, 0.7])

    def score(point):
        return -float(np.sum((point - optimum) ** 2))

    policy = PolicyGradient(len(optimum), seed=3)
    start = np.linalg.norm(policy.policy - optimum)
    for _ in range(40):  # batches that do not divide the population (15): 4 at a time
        points = policy.ask(4)
        policy.tell(points, [score(p) for p in points])
    assert np.linalg.norm(policy.policy - optimum) < 0.3 * start
    assert np.all((policy.policy >= 0) & (policy.policy <= 1))


def test_the_policy_gradient_stays_put_when_every_perturbation_scores_the_same():
    policy = PolicyGradient(3, seed=0)
    points = policy.ask(15)
    assert all(np.max(np.abs(p - 0.5)) <= 0.05 + 1e-12 for p in points)  # π ± ε
    policy.tell(points, [1.0] * 15)
    np.testing.assert_array_equal(policy.policy, [0.5, 0.5, 0.5])


@pytest.mark.parametrize("sampler", ["random", "policy-gradient"])
def test_each_sampler_runs_trials_through_the_cli(tmp_path, capsys, sampler):
    output = tmp_path / "best.yaml"
    arguments = ["--sampler", sampler, "--start", "ers210-trot", "--trials", "2"]
    assert main(["tune", "--quiet", *FAST, *arguments, "-o", str(output)]) == 0
    assert gait.load(output).name == "best"
    done = trials(sqlite(output), f"ers210-forward-{sampler}")
    assert [t.state for t in done] == [COMPLETE, COMPLETE]
    if sampler == "policy-gradient":  # its first policies: the start gait moved by ±ε
        ers210 = robots.load("ers210")
        shipped = space.shipped(ers210)
        centre = shipped.point(gait.resolve("ers210-trot", ers210))
        for trial in done:
            point = np.array([p.unit(trial.params[p.name]) for p in shipped.parameters])
            assert np.max(np.abs(point - centre)) <= 0.05 + 1e-6


def test_a_trial_asked_when_other_workers_already_filled_the_study_is_dropped(tmp_path):
    # Two workers can both see 5 of 6 trials taken and both ask for one: the storage numbers
    # trials one at a time, so the later-numbered one is over the count and is failed at once.
    shared = optuna.create_study(storage=sqlite(tmp_path / "race.yaml"), study_name="race")
    for value in range(5):
        shared.tell(shared.ask(), float(value))
    first, second = shared.ask(), shared.ask()
    assert storage.within_quota(shared, [first, second], 6) == [first]
    assert shared.trials[second.number].state == FAIL
    assert "over the study's trial count" in shared.trials[second.number].user_attrs["reason"]
    assert shared.trials[first.number].state == RUNNING


POPPER = """
import json, sys, optuna
from quadgait.tune import storage
optuna.logging.set_verbosity(optuna.logging.ERROR)
url, count = sys.argv[1], int(sys.argv[2])
shared = optuna.load_study(study_name="race", storage=storage.connect(url))
x = {"x": optuna.distributions.FloatDistribution(0.0, 1.0)}
print("ready", flush=True)
sys.stdin.readline()  # both start together
numbers = []
for _ in range(count):
    with storage.asking(url):
        storage.enqueue(shared, {}, storage.worker_name())
        numbers.append(shared.ask(x).number)
print(json.dumps(numbers), flush=True)
"""


def test_two_workers_asking_at_once_on_sqlite_never_take_the_same_trial(tmp_path, ers210):
    # On SQLite, Optuna's pop of a queued trial is no transaction: two workers each queueing
    # and asking 60 trials took 3 alike, and both ran them (a search's log said "trial 88 was
    # failed by another worker": the other had finished it). `storage.asking` serialises it ...
    url = sqlite(tmp_path / "race.yaml")
    optuna.create_study(storage=url, study_name="race")
    poppers = [
        subprocess.Popen([sys.executable, "-c", POPPER, url, "150"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
        for _ in range(2)
    ]  # fmt: skip
    try:
        for popper in poppers:
            assert popper.stdout.readline().strip() == "ready"
        for popper in poppers:
            popper.stdin.write("go\n")
            popper.stdin.flush()
        asked = [set(json.loads(popper.stdout.readline())) for popper in poppers]
    finally:
        for popper in poppers:
            popper.kill()
            popper.wait()
    assert [len(numbers) for numbers in asked] == [150, 150]
    assert not asked[0] & asked[1]
    # ... and a worker asks its trials within it: while another holds it, it waits.
    from quadgait.tune import study as study_module

    output = tmp_path / "best.yaml"
    settings = study_module.Settings(
        ers210, space.shipped(ers210), gait.resolve("ers210-trot", ers210), batch=2,
        output=output,
    )  # fmt: skip
    shared = study_module.open_study(settings)
    taken: list = []
    with storage.asking(settings.storage_url):
        asker = threading.Thread(
            target=lambda: taken.extend(
                study_module._ask(settings, shared, None, storage.worker_name())
            )
        )
        asker.start()
        asker.join(1.0)
        assert asker.is_alive() and not taken
    asker.join(30.0)
    assert len(taken) == 2


def test_a_worker_waits_for_the_last_trials_of_another_and_runs_them_again_if_it_dies(tmp_path):
    # The study is full only while another worker's trial runs: this worker must not end there
    # (a kill a moment later would leave the study one short, as a CI run saw); it waits, and
    # when the other dies, fails its trial and runs one of its own in its place.
    output = tmp_path / "best.yaml"
    url = sqlite(output)
    command = ["tune", "--quiet", *FAST, "--batch", "1", "--storage", url, "-o", str(output)]
    assert main([*command, "--trials", "2"]) == 0
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        shared = optuna.load_study(study_name=STUDY, storage=url)
        held = shared.ask()
        held.set_user_attr("worker", f"{storage.HOST}:{other.pid}")
        threading.Timer(3.0, other.kill).start()
        started = time.monotonic()
        assert main([*command, "--trials", "3"]) == 0
        assert time.monotonic() - started > 2.5  # it waited for the other worker
    finally:
        other.kill()
        other.wait()
    every = trials(url)
    assert [t.state for t in every].count(COMPLETE) == 3
    assert every[held.number].state == FAIL


# --- PostgreSQL: several workers, one study -------------------------------------------------


def _postgres_binaries() -> Path | None:
    found = sorted(
        glob.glob("/usr/lib/postgresql/*/bin/initdb"),
        key=lambda path: int(Path(path).parts[-3]) if Path(path).parts[-3].isdigit() else 0,
    )
    return Path(found[-1]).parent if found else None


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def postgres_url():
    """A throwaway PostgreSQL server (its own cluster in a temporary folder), and a database
    URL on it; the server is stopped and the folder removed afterwards. PostgreSQL refuses to
    run as root: as root, it runs as the system user `quadgait-pg` (created if missing)."""
    pytest.importorskip("psycopg", reason="psycopg is in the dev extra")
    binaries = _postgres_binaries()
    if binaries is None:
        pytest.skip(
            "PostgreSQL is not installed (/usr/lib/postgresql/*/bin/initdb): "
            "apt-get install postgresql, as scripts/system-packages.sh does"
        )
    prefix: list[str] = []
    user = pwd.getpwuid(os.getuid()).pw_name
    if os.getuid() == 0:
        user = "quadgait-pg"
        try:
            pwd.getpwnam(user)
        except KeyError:
            if shutil.which("useradd") is None:
                pytest.skip("running as root without useradd: no user to run PostgreSQL as")
            subprocess.run(
                ["useradd", "--system", "--no-create-home", "--shell", "/usr/sbin/nologin", user],
                check=True,
            )
        prefix = ["runuser", "-u", user, "--"]
    folder = Path(tempfile.mkdtemp(prefix="quadgait-pg-"))
    os.chmod(folder, 0o700)
    entry = pwd.getpwnam(user)
    os.chown(folder, entry.pw_uid, entry.pw_gid)
    data, log, port = folder / "data", folder / "server.log", _free_port()

    def as_user(*command: str | Path) -> None:
        result = subprocess.run(
            [*prefix, *map(str, command)], cwd=folder, capture_output=True, text=True, timeout=60
        )
        if result.returncode != 0:
            server_log = log.read_text() if log.exists() else ""
            pytest.fail(f"{command[0]} failed:\n{result.stdout}{result.stderr}{server_log}")

    options = f"-k {folder} -p {port} -c listen_addresses=127.0.0.1 -c fsync=off"
    try:
        as_user(binaries / "initdb", "-D", data, "-U", user, "-A", "trust", "-E", "UTF8",
                "--no-locale", "--no-sync")  # fmt: skip
        as_user(binaries / "pg_ctl", "-D", data, "-l", log, "-w", "-t", "30", "-o", options,
                "start")  # fmt: skip
        as_user(binaries / "createdb", "-h", "127.0.0.1", "-p", str(port), "-U", user, "quadgait")
        yield f"postgresql+psycopg://{user}@127.0.0.1:{port}/quadgait"
    finally:
        if (data / "postmaster.pid").exists():
            with contextlib.suppress(Exception):
                as_user(binaries / "pg_ctl", "-D", data, "-m", "immediate", "-w", "stop")
        shutil.rmtree(folder, ignore_errors=True)


def test_two_workers_fill_one_postgresql_study_with_exactly_the_trials_asked(
    tmp_path, postgres_url
):
    shared = [*FAST, "--batch", "1", "--storage", postgres_url, "--study", "shared"]
    workers = [
        subprocess.Popen(
            tune_command(*shared, "--trials", "6", "-o", str(tmp_path / f"{name}.yaml")),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name in ("first", "second")
    ]
    try:
        results = [worker.communicate(timeout=300) for worker in workers]
    finally:
        for worker in workers:
            if worker.poll() is None:
                worker.kill()
                worker.communicate()
    for worker, (_, err) in zip(workers, results, strict=True):
        assert worker.returncode == 0, err
    study = optuna.load_study(study_name="shared", storage=postgres_url)
    finished = study.get_trials(deepcopy=False, states=(COMPLETE,))
    assert len(finished) == 6
    assert not study.get_trials(deepcopy=False, states=(RUNNING,))
    assert {t.user_attrs["worker"].rpartition(":")[2] for t in finished} == {
        str(worker.pid) for worker in workers
    }
    assert study.user_attrs == {"robot": "ers210", "objective": "forward"}
    for name in ("first", "second"):  # each worker writes the study's best gait when it ends
        assert gait.load(tmp_path / f"{name}.yaml").name == name


def _workers(tmp_path, storage_url: str, *options: str) -> list[subprocess.Popen]:
    """Two `tune` workers on one study: the first runs batches of 3 trials (≈ 8 s here,
    longer than the grace of 5 heartbeats of 1 s), the second batches of 1, so that the second
    looks for dead workers' trials (before each batch) while the first's batch runs on."""
    return [
        subprocess.Popen(
            tune_command(
                *SLOW_BATCHES,
                "--batch",
                batch,
                *options,
                "--storage",
                storage_url,
                "--study",
                "shared",
                "-o",
                str(tmp_path / f"{name}.yaml"),
            ),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name, batch in (("first", "3"), ("second", "1"))
    ]


SLOW_BATCHES = ["--robots", "1", "--seconds", "6", "--no-verify", "--heartbeat", "1",
                "--finalists", "1"]  # fmt: skip


@pytest.mark.parametrize("database", ["sqlite", "postgresql"])
def test_workers_never_fail_each_others_live_trials_however_slow_their_batches(
    tmp_path, database, request
):
    url = (
        request.getfixturevalue("postgres_url")
        if database == "postgresql"
        else f"sqlite:///{tmp_path / 'shared.db'}"
    )
    workers = _workers(tmp_path, url, "--trials", "6")
    try:
        results = [worker.communicate(timeout=300) for worker in workers]
    finally:
        for worker in workers:
            if worker.poll() is None:
                worker.kill()
                worker.communicate()
    for worker, (_, err) in zip(workers, results, strict=True):
        assert worker.returncode == 0, err
        assert "was failed by another worker" not in err
    every = optuna.load_study(study_name="shared", storage=url).get_trials(deepcopy=False)
    complete = [t for t in every if t.state == COMPLETE]
    assert len(complete) == 6
    assert len({t.user_attrs["worker"] for t in complete}) == 2  # both worked, both lived
    # the only failed trials: those asked beyond the study's count (`within_quota`)
    assert all("over the study's trial count" in t.user_attrs.get("reason", "")
               for t in every if t.state == FAIL)  # fmt: skip
    # and the batches did outlast the grace: the test saw what it is about
    grace = storage.GRACE * 1
    assert max((t.datetime_complete - t.datetime_start).total_seconds() for t in complete) > grace


def test_a_killed_worker_leaves_only_its_own_trials_failed_and_the_other_finishes(tmp_path):
    url = f"sqlite:///{tmp_path / 'shared.db'}"
    first, second = _workers(tmp_path, url, "--trials", "6")
    try:
        with_trials = lambda pid: any(  # noqa: E731
            t.state == RUNNING and t.user_attrs.get("worker", "").endswith(f":{pid}")
            for t in _trials_now(url)
        )
        wait_for(first, lambda: with_trials(first.pid) and with_trials(second.pid), timeout=120)
        os.kill(first.pid, signal.SIGKILL)
        first.wait(timeout=30)
        _, err = second.communicate(timeout=300)
    finally:
        for worker in (first, second):
            if worker.poll() is None:
                worker.kill()
            worker.communicate()
    assert second.returncode == 0, err
    every = optuna.load_study(study_name="shared", storage=url).get_trials(deepcopy=False)
    failed = [t for t in every if t.state == FAIL and "reason" not in t.user_attrs]
    assert failed and all(t.user_attrs["worker"].endswith(f":{first.pid}") for t in failed)
    complete = [t for t in every if t.state == COMPLETE]
    assert len(complete) == 6  # the living worker filled the study
    assert not [t for t in every if t.state in (RUNNING, WAITING) and "worker" in t.user_attrs]


def test_a_trial_whose_worker_died_before_its_first_heartbeat_is_failed_after_the_grace(tmp_path):
    # A worker killed between asking a trial and beating for it leaves a running trial that
    # Optuna's stale check never sees, and that may name a living worker (a trial queued by
    # one worker and asked by another): here it names this very process. CI once hung for
    # 300 s on such a trial, counted as running forever.
    rdb = optuna.storages.RDBStorage(
        f"sqlite:///{tmp_path / 'orphans.db'}", heartbeat_interval=1, grace_period=1
    )
    study = optuna.create_study(study_name="shared", storage=rdb)
    distributions = {"x": optuna.distributions.FloatDistribution(0, 1)}
    named = {"worker": storage.worker_name()}
    orphan, beating = (study.ask(distributions) for _ in range(2))
    for trial in (orphan, beating):
        trial.set_user_attr("worker", named["worker"])
    time.sleep(1.5)  # past the grace
    rdb.record_heartbeat(beating._trial_id)  # it beats: its worker lives
    fresh = study.ask(distributions)  # asked just now: its first heartbeat may yet come
    assert storage.fail_orphans(study) == 1
    states = {t.number: t.state for t in study.get_trials(deepcopy=False)}
    assert states == {orphan.number: FAIL, beating.number: RUNNING, fresh.number: RUNNING}


def _trials_now(url: str) -> list[optuna.trial.FrozenTrial]:
    try:
        return optuna.load_study(study_name="shared", storage=url).get_trials(deepcopy=False)
    except Exception:  # not made yet, or busy
        return []


def test_the_result_is_the_finalist_best_on_fresh_robots_and_the_report_says_so(tmp_path):
    output = tmp_path / "best.yaml"
    # 2 trials, both finalists: the least that has a choice to make among the finalists.
    command = ["tune", "--quiet", *FAST, "--trials", "2", "--finalists", "2", "-o", str(output)]
    assert main(command) == 0
    report = json.loads((tmp_path / "best.report.json").read_text())
    finalists = report["finalists"]
    assert len(finalists) == 2
    chosen = max(finalists, key=lambda row: (row["fresh"], -row["trial"]))
    assert report["best_trial"] == chosen["trial"]
    # The search's own order: best search score first.
    assert [row["search"] for row in finalists] == sorted(
        (row["search"] for row in finalists), reverse=True
    )
    assert "walked again on 6 robots drawn afresh" in (tmp_path / "best.report.md").read_text()


def test_jobs_runs_worker_processes_that_fill_one_study_exactly(tmp_path):
    output = tmp_path / "best.yaml"
    command = [*FAST, "--batch", "1", "--finalists", "1", "--jobs", "2", "--trials", "16"]
    finished = subprocess.run(
        tune_command(*command, "-o", str(output)), capture_output=True, text=True, timeout=300
    )
    assert finished.returncode == 0, finished.stderr
    done = trials(sqlite(output), states=(COMPLETE,))
    assert len(done) == 16
    assert len({t.user_attrs["worker"] for t in done}) == 2  # both processes took trials
