"""Where does the robot do its costly work? In a process of its own: `Background`.

The robot's costly work off the loop (a new gait's own step limits, 45 ms; whether each gait
it keeps can be walked, tens of ms a gait) used to run in niced threads of the robot's process.
But threads share the interpreter's lock: a niced thread that holds it and is then preempted
by some other process holds up the real-time loop, which cannot run a line of Python until it
gets the lock back (priority inversion). On a loaded machine (three busy processes on two
cores) one `list_gaits` so took 4 s, with 28 late frames and a frame computed in 92 ms; with a
real robot's 100 ms watchdog, a browser opening the studio beside it made the servos go limp.
A process of its own has its own lock: the loop's threads only wait for its answer.

The worker is `python -m quadgait.link.background`, started on the first piece of work (`run`;
a second or so to import): a robot that never changes gait starts none. Each piece goes to it
pickled, with its answer, over the worker's stdin and stdout, one at a time. (Not
`multiprocessing`: its workers import the parent's main module, which a robot started from a
test runner or an interactive session does not have as a file.) A worker that dies is started
again for the next piece.
"""

from __future__ import annotations

import pickle
import signal
import struct
import subprocess
import sys
import threading
from collections.abc import Callable
from typing import Any, BinaryIO, TypeVar

T = TypeVar("T")

_LENGTH = struct.Struct("<Q")


class Background:
    """One worker process for a robot's costly work, started when first needed."""

    def __init__(self, nice: int = 10) -> None:
        self.nice = nice
        self._worker: subprocess.Popen | None = None
        self._lock = threading.Lock()  # one piece of work at a time
        self._closed = False

    def run(self, function: Callable[..., T], *arguments: Any) -> T:
        """`function(*arguments)` in the worker process (both picklable: a module's function);
        waits for it here without holding the interpreter's lock. Raises what it raised, or
        RuntimeError when the worker broke or the robot is stopping."""
        with self._lock:
            if self._closed:
                raise RuntimeError("the robot's background work has stopped")
            worker = self._started()
            try:
                _send(worker.stdin, (function, arguments))
                ok, value = _receive(worker.stdout)
            except (OSError, EOFError, pickle.UnpicklingError) as error:
                self._worker = None
                raise RuntimeError(f"the robot's background process broke: {error}") from None
        if not ok:
            raise value
        return value

    def start(self) -> None:
        """Start the worker now (it takes a second or so to import), not at the first `run`."""
        with self._lock:
            if not self._closed:
                self._started()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            worker, self._worker = self._worker, None
        if worker is not None:
            worker.stdin.close()  # the worker's end: it exits
            try:
                worker.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                worker.kill()

    def _started(self) -> subprocess.Popen:
        if self._worker is None or self._worker.poll() is not None:
            self._worker = subprocess.Popen(
                [sys.executable, "-m", "quadgait.link.background", str(self.nice)],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
            )
        return self._worker


def _send(stream: BinaryIO, message: Any) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def _receive(stream: BinaryIO) -> Any:
    header = stream.read(_LENGTH.size)
    if len(header) < _LENGTH.size:
        raise EOFError("the worker ended")
    size = _LENGTH.unpack(header)[0]
    data = stream.read(size)
    if len(data) < size:
        raise EOFError("the worker ended mid-answer")
    return pickle.loads(data)


def _work(nice: int) -> None:
    """The worker: each piece of work from stdin, its answer (ok, value) to stdout, until
    stdin ends."""
    from quadgait import scheduling

    # A Ctrl-C at the terminal reaches the whole process group: the robot stops, and closes
    # this worker's stdin (so does its death).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    scheduling.background(nice)
    requests, answers = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # (what the work prints must not mix with the answers)
    while True:
        try:
            function, arguments = _receive(requests)
        except EOFError:
            return
        try:
            answer = (True, function(*arguments))
        except Exception as error:  # handed back to the caller, who raises it
            answer = (False, error)
        try:
            _send(answers, answer)
        except (pickle.PicklingError, TypeError, AttributeError) as error:
            _send(answers, (False, RuntimeError(f"an answer that cannot be sent: {error}")))


if __name__ == "__main__":
    _work(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
