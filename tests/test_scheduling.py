"""The control loop asks for real-time scheduling; its background threads stay ordinary."""

from __future__ import annotations

import logging
import os
import threading
import time

import pytest

from quadgait import gait, robots, scheduling
from quadgait.link import protocol
from quadgait.link.robot import Controller
from quadgait.sim.backend import SimulatedBackend

ERS210 = robots.load("ers210")

pytestmark = pytest.mark.skipif(
    not hasattr(os, "sched_getscheduler"), reason="POSIX scheduling only"
)


def _allowed() -> bool:
    """Whether this process may use SCHED_FIFO (root, CAP_SYS_NICE, an rtprio limit)."""
    result = []

    def attempt() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            result.append(True)
        except OSError:
            result.append(False)

    thread = threading.Thread(target=attempt)
    thread.start()
    thread.join()
    return result[0]


def test_the_loop_runs_ahead_of_ordinary_threads_where_the_system_allows(caplog):
    caplog.set_level(logging.INFO, "quadgait.robot")
    controller = Controller(ERS210, gait.preset("trot"), SimulatedBackend(ERS210), priority=True)
    controller.start()
    try:
        deadline = time.monotonic() + 60  # a liveness deadline, for a loaded machine
        while "control loop" not in caplog.text and time.monotonic() < deadline:
            time.sleep(0.01)
        policy = os.sched_getscheduler(controller._thread.native_id)
        if _allowed():
            assert policy == os.SCHED_FIFO
            assert "real-time priority 10" in caplog.text
        else:
            assert policy == os.SCHED_OTHER
            assert "runs without real-time priority" in caplog.text
        # A gait change starts the step-limit thread from the loop: an ordinary one.
        change = protocol.decode(b'{"type": "set_gait", "id": 1, "gait": {"beta": 0.45}}')
        controller.submit(controller.prepare(change), lambda message: None)
        # Until the loop has taken the change and each thread's start has set its policy (a
        # new thread inherits the loop's until then): not a fixed 0.3 s, for a loaded machine.
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            workers = step_limit_threads()
            if workers and all(ordinary(worker) for worker in workers):
                break
            time.sleep(0.01)
        assert workers
        for worker in workers:
            assert ordinary(worker)
    finally:
        controller.stop()


def step_limit_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name.startswith("step-limits")]


def ordinary(thread: threading.Thread) -> bool:
    try:
        return os.sched_getscheduler(thread.native_id) == os.SCHED_OTHER
    except ProcessLookupError:  # ended meanwhile: no thread of the loop's class is left
        return True


def test_a_background_thread_is_ordinary_and_niced():
    seen = {}

    def work() -> None:
        scheduling.background(7)
        seen["policy"] = os.sched_getscheduler(0)
        seen["nice"] = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())

    thread = threading.Thread(target=work)
    thread.start()
    thread.join()
    assert seen["policy"] == os.SCHED_OTHER
    assert seen["nice"] >= 7
