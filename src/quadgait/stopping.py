"""What does Ctrl-C mean? A request to stop, which the work checks; a second one aborts.

Long commands (`tune`, `calibrate`, `walk`, `robot`, `studio`, `replay`) run inside a
`StopOnSignal`. The first SIGINT (Ctrl-C) or SIGTERM only sets a flag and says what happens
next; the work checks `requested` between its steps (a batch of trials, a motion frame) and
winds down: it keeps what it finished, writes its files, and the command exits 130. A second
signal aborts at once (`os._exit`), for when winding down takes too long.

A handler that raises `KeyboardInterrupt` instead would be unreliable: the exception lands
wherever the main thread happens to be, and a library that runs Python code from a callback
(SQLAlchemy's garbage-collection hooks, say) reports it as "Exception ignored" and goes on, so
that a user's Ctrl-C is swallowed. A flag cannot be swallowed.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable

STOPPED = 130
"""The exit status of a command stopped by a signal (128 + SIGINT), as shells report Ctrl-C."""
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stopped(Exception):  # noqa: N818 - it names what happened, as KeyboardInterrupt does
    """Raised by work that checked `StopOnSignal.requested` in the middle of a step it cannot
    finish (a batch of simulated runs): the step's results are dropped."""


_active: list[StopOnSignal] = []
"""The `StopOnSignal`s entered and not yet left, innermost last."""
_early: list[int] = []
"""A signal that came after `catch_early` and before any `StopOnSignal` was entered."""


def requested() -> bool:
    """Whether a stop was asked of any `StopOnSignal` now entered (False outside them): the
    default check of work that runs inside a command without being handed one."""
    return any(stop.requested for stop in _active)


def wait(timeout: float) -> bool:
    """Sleep up to `timeout` seconds, less if a stop is asked of a `StopOnSignal` now entered
    (checked every 0.1 s); whether one was: a server's main loop."""
    deadline = time.monotonic() + timeout
    while not requested():
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        time.sleep(min(0.1, left))
    return True


def catch_early() -> None:
    """From now on a first SIGINT or SIGTERM is held until a `StopOnSignal` is entered (the
    `quadgait` command calls this before its imports, which take seconds); a second one
    before that exits with status 130 at once."""

    def hold(number: int, frame: object) -> None:
        if _early:
            os._exit(STOPPED)
        _early.append(number)

    if threading.current_thread() is threading.main_thread():
        for number in SIGNALS:
            signal.signal(number, hold)


def early_signal() -> int | None:
    """The signal `catch_early` holds, if one came and no `StopOnSignal` took it yet."""
    return _early[0] if _early else None


class StopOnSignal:
    """Within `with StopOnSignal(...) as stop:`, SIGINT and SIGTERM set `stop.requested`.

    `announce` is printed (to stderr) at the first signal: what the command does now (None:
    nothing, as in a helper process whose parent speaks for it). Functions
    added with `on_request` run at the first signal (in the handler: they must be quick and
    thread-safe, e.g. set an event or forward the signal to helper processes); `on_abort` ones
    at the second, before the process exits with status 130. Outside the main thread (tests
    that call commands from a thread) no handler can be installed: the object then only holds
    the flag, which `request()` sets.
    """

    def __init__(
        self,
        announce: str | None = "stopping",
        abort_hint: bool = True,
        signals: tuple[int, ...] = SIGNALS,
    ) -> None:
        self.announce = announce
        self.abort_hint = abort_hint
        self.signals = signals
        self._event = threading.Event()
        self._signal: int | None = None
        self._previous: dict[int, object] = {}
        self._on_request: list[Callable[[], None]] = []
        self._on_abort: list[Callable[[], None]] = []

    @property
    def requested(self) -> bool:
        return self._event.is_set()

    @property
    def signal_name(self) -> str | None:
        """The signal that asked to stop ("SIGINT", "SIGTERM"), or None."""
        return signal.Signals(self._signal).name if self._signal is not None else None

    def wait(self, timeout: float | None = None) -> bool:
        """Sleep until a stop is requested or `timeout` passes; whether one was."""
        return self._event.wait(timeout)

    def on_request(self, action: Callable[[], None]) -> None:
        self._on_request.append(action)

    def on_abort(self, action: Callable[[], None]) -> None:
        self._on_abort.append(action)

    def request(self, number: int = signal.SIGINT) -> None:
        """Ask to stop, as the first signal does (no message): this one and every
        `StopOnSignal` it was entered within (a command's parts stop with it)."""
        for stop in [self, *_active]:
            if not stop.requested:
                stop._signal = number
                stop._event.set()
                for action in stop._on_request:
                    action()

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for number in self.signals:
                self._previous[number] = signal.signal(number, self._handle)
        asked = [stop for stop in _active if stop.requested]
        _active.append(self)
        if _early:
            self._handle(_early.pop(), None)
        elif asked:  # entered within work already asked to stop: stopped from the start
            self._signal = asked[0]._signal
            self._event.set()
        return self

    def __exit__(self, *exc: object) -> None:
        for number, previous in self._previous.items():
            signal.signal(number, previous)
        self._previous.clear()
        if self in _active:
            _active.remove(self)

    def _handle(self, number: int, frame: object) -> None:
        if self.requested:
            if self.announce is not None:
                _say(f"\n{signal.Signals(number).name} again: aborting now")
            for action in self._on_abort:
                with contextlib.suppress(Exception):  # aborting: nothing may stop it
                    action()
            os._exit(STOPPED)
        if self.announce is not None:
            hint = " (Ctrl-C again aborts at once)" if self.abort_hint else ""
            _say(f"\n{signal.Signals(number).name}: {self.announce}{hint}")
        self.request(number)


def _say(message: str) -> None:
    """Write to stderr's file descriptor directly: a handler that printed through sys.stderr
    while the interrupted code was printing would fail with "reentrant call"."""
    with contextlib.suppress(OSError):  # stderr closed: the flag matters, not the message
        os.write(2, (message + "\n").encode())
