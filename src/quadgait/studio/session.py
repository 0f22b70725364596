"""How does the studio talk to the robot? One session over the TCP protocol, kept alive.

`Session` owns the `RobotClient`, the outbox of changes not yet sent, the sender and listener
threads, the reconnection and the periodic sync; it never touches the page. It reports what
the robot really did through callbacks, each called from one of its threads:

* `on_gait(gait, changed)` — the robot's gait (a reply, a load, a reconnection, a sync);
* `on_rejection(refusal)` — the robot refused a change (`Refusal`) and keeps its last valid gait;
* `on_telemetry(message)` — one telemetry message (about `TELEMETRY_RATE` Hz);
* `on_step_limits(limits)` — the step limits the robot walks with now (`RobotStepLimits`);
* `on_gait_names(names)` — the robot's `list_gaits` reply, once the fetcher got one the page
  has not had (its first ask timed out on a loaded machine, or the robot came back);
* `on_connection(connected)` — the connection was lost or is back;
* `on_done(kind, argument)` — an action ("save", "reset") the robot carried out, or its
  answer to "start_recording" / "stop_recording" (its `recording`, or {"error": why not});
* `on_notice(title, body, colour, seconds)` — something to tell the person at the page.

Threads: viser calls the control callbacks from its own threads; they only record the newest
wish (`Outbox`). The sender thread sends those wishes in order, newest value wins, so a slider
dragged fast costs one request per frame at most. The listener thread reads telemetry and,
when the connection is gone, reconnects; it never waits on a request, so each telemetry
message costs the page only its drawing. The fetcher thread asks the robot what telemetry says
has changed: the step limits whenever telemetry carries a new `step_limits_id` (the robot
computed them; the studio never computes them again), the robot's gait then and every
`SYNC_PERIOD` seconds, to follow changes made by anyone else, and the robot's list of gaits
until it has one (after a start whose ask went unanswered, and after each reconnection).

Besides the robot's gait the session keeps what the page needs to say about it: the gait as
last loaded or saved (`loaded`, so the page can say "modified"), the last refusal until a later
change is accepted or `REFUSAL_SHOWN` seconds pass, and whether anyone has driven yet.
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgait.feasibility import StepLimits
from quadgait.gait import Gait
from quadgait.link.client import RobotClient, RobotError
from quadgait.robots import LEG_NAMES

log = logging.getLogger("quadgait.studio")

TELEMETRY_RATE = 30.0
"""Hz of telemetry the studio asks for (the 3D view's frame rate)."""
SYNC_PERIOD = 2.0
"""Seconds between checks for gait changes made by anyone else."""
REFUSAL_SHOWN = 20.0
"""Seconds a refusal stays on the page, unless a later change is accepted first."""


def _ignore(*_: Any) -> None:
    pass


@dataclass(frozen=True)
class Refusal:
    """A change the robot refused: `asked` (the gait fields sent, SI units; empty for an
    action such as a load), the robot's `error` (its message and field), and when."""

    error: RobotError
    asked: dict[str, Any]
    at: float  # time.monotonic()


@dataclass(frozen=True)
class RobotStepLimits:
    """The step limits a robot walks with (its `get_step_limits` reply): `limits` for its gait
    named `gait`, `final` once they are that gait's own (just after a switch the robot runs on
    the previous gait's for a few frames), the largest command (vx, vy, wz) in each direction
    of `quadgait.command.DIRECTIONS`, and the robot's `id` of them."""

    id: int
    gait: str
    final: bool
    limits: StepLimits
    largest: dict[str, tuple[float, float, float]]

    @classmethod
    def from_reply(cls, reply: dict[str, Any]) -> RobotStepLimits:
        length = np.array([reply["length"][name] for name in LEG_NAMES], dtype=float)[None]
        whole = reply.get("reach")
        reach = (
            None
            if whole is None
            else np.array([whole[name] for name in LEG_NAMES], dtype=float)[None]
        )
        return cls(
            id=int(reply["step_limits_id"]),
            gait=str(reply["gait"]),
            final=bool(reply["final"]),
            limits=StepLimits(np.asarray(reply["directions"], dtype=float), length, reach),
            largest={  # null: no limit that way (no leg's stroke grows along it)
                name: tuple(math.inf if part is None else float(part) for part in value)
                for name, value in reply["largest"].items()
            },
        )


def same_gait(one: Gait, other: Gait) -> bool:
    """Whether two gaits walk alike: every parameter equal, whatever their names."""
    return one.model_copy(update={"name": other.name}) == other


class Outbox:
    """The newest gait changes and command not yet sent (callbacks put, the sender takes)."""

    def __init__(self) -> None:
        self.condition = threading.Condition()
        self.gait: dict[str, Any] = {}
        self.command: tuple[float, float, float] | None = None
        # ("load", name), ("save", name), ("reset", None), ("file", gait fields read from a file),
        # ("start_recording", {"name": ...} or {}), ("stop_recording", {})
        self.actions: list[tuple[str, Any]] = []

    def pending(self, field: str, default: Any) -> Any:
        """The gait value waiting to be sent for `field`, else `default`."""
        with self.condition:
            return self.gait.get(field, default)

    def put(self, gait: dict | None = None, command=None, action=None) -> None:
        with self.condition:
            if gait:
                self.gait.update(gait)
            if command is not None:
                self.command = command
            if action is not None:
                self.actions.append(action)
            self.condition.notify()

    def take(self, timeout: float) -> tuple[dict, Any, list] | None:
        with self.condition:
            if not (self.gait or self.command is not None or self.actions):
                self.condition.wait(timeout)
            if not (self.gait or self.command is not None or self.actions):
                return None
            taken = (self.gait, self.command, self.actions)
            self.gait, self.command, self.actions = {}, None, []
            return taken


class Session:
    """The studio's connection to the robot at `host:port`; `start` begins its threads."""

    def __init__(self, host: str, port: int, token: str | None = None) -> None:
        self.address = (host, port)
        self.token = token
        self.client: RobotClient | None = self._connect()
        self.info: dict[str, Any] = self.client.info
        self.gait = Gait.model_validate(self.info["gait"])
        self.loaded = self.gait  # as last loaded (by anyone) or saved: "modified" is against it
        self.command = (0.0, 0.0, 0.0)
        self.driven = False  # whether this studio has sent a walk command other than a stop
        self.state: dict[str, Any] = {}  # the last telemetry message
        self.step_limits: RobotStepLimits | None = None  # the robot's, as last fetched
        # The newest `step_limits_id` the robot announced (None: a robot that announces none).
        self._limits_announced: int | None = self.info.get("step_limits_id")
        self.connected = True
        self.fallen = False
        self.refusal: Refusal | None = None  # the last refused change, until a later one passes
        self.outbox = Outbox()
        self.on_gait: Callable[[Gait, bool], None] = _ignore
        self.on_rejection: Callable[[Refusal], None] = _ignore
        self.on_telemetry: Callable[[dict[str, Any]], None] = _ignore
        self.on_step_limits: Callable[[RobotStepLimits], None] = _ignore
        self.on_gait_names: Callable[[dict[str, Any]], None] = _ignore
        self.on_connection: Callable[[bool], None] = _ignore
        self.on_done: Callable[[str, Any], None] = _ignore
        self.on_notice: Callable[..., None] = _ignore
        self._closing = threading.Event()
        self._fetch = threading.Event()  # the fetcher has something to ask (or is closing)
        self._fetch.set()  # the step limits, at once
        self._synced = 0.0
        self._gait_names_known = False  # whether a `list_gaits` reply reached the page
        self._threads = [
            threading.Thread(target=self._send_loop, name="studio-sender", daemon=True),
            threading.Thread(target=self._listen_loop, name="studio-listener", daemon=True),
            threading.Thread(target=self._fetch_loop, name="studio-fetcher", daemon=True),
        ]

    def start(self) -> None:
        for thread in self._threads:
            thread.start()

    def close(self) -> None:
        self._closing.set()
        self._fetch.set()
        with self.outbox.condition:
            self.outbox.condition.notify_all()
        for thread in self._threads:
            if thread.is_alive():
                thread.join(timeout=3.0)
        if self.client is not None:
            self.client.close()

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Send this walk command (m/s, m/s, rad/s) soon; the newest wins."""
        self.command = (float(vx), float(vy), float(wz))
        self.driven = self.driven or any(self.command)
        self.outbox.put(command=self.command)

    @property
    def modified(self) -> bool:
        """Whether the robot's gait differs from the gait as last loaded or saved."""
        return not same_gait(self.gait, self.loaded)

    def current_refusal(self, now: float | None = None) -> Refusal | None:
        """The last refusal, while no later change has passed and for `REFUSAL_SHOWN` s."""
        refusal = self.refusal
        now = time.monotonic() if now is None else now
        if refusal is None or now - refusal.at > REFUSAL_SHOWN:
            return None
        return refusal

    def settled_step_limits(self) -> StepLimits | None:
        """The robot's step limits for its gait, once they are that gait's own and no newer
        ones are announced; None until then (right after a gait switch, for a few frames)."""
        shown = self.step_limits
        if shown is None or not shown.final:
            return None
        if self._limits_announced is not None and self._limits_announced != shown.id:
            return None
        return shown.limits

    def gait_names(self) -> dict[str, Any] | None:
        """The robot's `list_gaits` reply: {"shipped": [...], "saved": [...]} and, from robots
        that say which they can walk, "gaits": [{"name", "source", "walkable", "why_not"}];
        None if it cannot say now."""
        if self.client is None:
            return None
        with contextlib.suppress(RobotError, ConnectionError, TimeoutError, OSError):
            names = self.client.list_gaits()
            self._gait_names_known = True
            return names
        return None

    def motion_names(self) -> list[str] | None:
        """The names of the robot's shipped motions (`list_motions`); None if it cannot say."""
        if self.client is None:
            return None
        with contextlib.suppress(RobotError, ConnectionError, TimeoutError, OSError):
            return [entry["name"] for entry in self.client.list_motions()["motions"]]
        return None

    # -- the connection --------------------------------------------------------------------------

    def _connect(self) -> RobotClient:
        host, port = self.address
        try:
            client = RobotClient(host, port, token=self.token, name="studio")
        except OSError as error:
            raise ConnectionError(
                f"cannot reach the robot at {host}:{port} ({error}); start one with "
                f"`quadgait robot`, or leave out --robot to let the studio start a simulated one"
            ) from None
        client.subscribe(TELEMETRY_RATE)
        return client

    def _lost(self, reason: str) -> None:
        if not self.connected:
            return
        self.connected = False
        log.warning("robot connection lost: %s", reason)
        self.on_notice(
            "Robot disconnected",
            f"The connection to the robot at {self.address[0]}:{self.address[1]} was lost "
            f"({reason}). The studio keeps trying to reconnect.",
            "red",
        )
        self.on_connection(False)

    def _reconnect(self) -> bool:
        try:
            client = self._connect()
        except (OSError, TimeoutError, RobotError):  # not back yet, or not answering properly
            return False
        old, self.client = self.client, client
        if old is not None:
            old.close()
        self.connected = True
        self._limits_announced = client.info.get("step_limits_id")
        self.step_limits = None  # a restarted robot counts its limits afresh
        self._gait_names_known = False  # ... and may have other gaits saved
        self._fetch.set()
        self._accepted(Gait.model_validate(client.info["gait"]), loaded=True)
        self.on_notice("Robot connected", "The robot is back; its gait is shown.", "green", 4.0)
        self.on_connection(True)
        return True

    # -- sending changes -------------------------------------------------------------------------

    def _send_loop(self) -> None:
        while not self._closing.is_set():
            taken = self.outbox.take(timeout=0.5)
            if taken is None or self.client is None:
                continue
            changes, command, actions = taken
            try:
                for kind, argument in actions:
                    self._act(kind, argument)
                if changes:
                    self._send_gait(changes)
                if command is not None:
                    self.client.set_command(*command)
            except (ConnectionError, TimeoutError, OSError) as error:
                self._lost(str(error))
            except Exception as error:  # e.g. a value JSON cannot carry: say so, keep sending
                log.exception("could not send %s", taken)
                self.on_notice("Not sent", f"{type(error).__name__}: {error}", "red", 10.0)

    def _send_gait(self, changes: dict[str, Any], loaded: bool = False) -> None:
        try:
            result = self.client.set_gait(**changes)
        except RobotError as error:
            self._rejected(error, changes)
            return
        self._accepted(Gait.model_validate(result["gait"]), loaded)

    def _act(self, kind: str, argument: Any) -> None:
        client = self.client
        try:
            if kind == "load":
                gait = Gait.model_validate(client.load_gait(argument)["gait"])
                self._accepted(gait, loaded=True)
            elif kind == "file":
                self._send_gait(argument, loaded=True)
            elif kind == "save":
                client.save_gait(argument)
                self.loaded = self.gait
                self.refusal = None
                self.on_done(kind, argument)
                self.on_notice(
                    "Gait saved", f"The robot keeps this gait as {argument!r}.", "green", 4
                )
            elif kind == "reset":
                client.reset()
                self.fallen = False
                self.on_done(kind, argument)
            elif kind in ("play_motion", "stop_motion"):
                try:
                    if kind == "play_motion":
                        client.play_motion(**argument)
                    else:
                        client.stop_motion()
                except RobotError as error:  # a motion's refusal: not the gait's
                    self.on_notice("The robot refused the motion", error.message, "red", 10.0)
            elif kind in ("start_recording", "stop_recording"):
                try:
                    status = getattr(client, kind)(**argument)["recording"]
                except RobotError as error:  # e.g. one runs already: not a gait's refusal
                    status = {"error": error.message}
                self.on_done(kind, status)
        except RobotError as error:
            self._rejected(error, {})

    def _accepted(self, gait: Gait, loaded: bool = False) -> None:
        """The robot has `gait` (`loaded`: as loaded, not changed; a new name counts too)."""
        changed = gait != self.gait
        self.gait = gait
        if loaded or gait.name != self.loaded.name:
            self.loaded = gait
        self.refusal = None
        self.on_gait(gait, changed)

    def _rejected(self, error: RobotError, asked: dict[str, Any]) -> None:
        self.refusal = Refusal(error, asked, time.monotonic())
        self.on_rejection(self.refusal)

    # -- telemetry -------------------------------------------------------------------------------

    def _listen_loop(self) -> None:
        while not self._closing.is_set():
            client = self.client
            if client is None or not client.connected:
                self._lost("the robot closed the connection")
                if not self._reconnect():
                    self._closing.wait(1.0)
                continue
            for message in client.telemetry(timeout=1.0):
                try:
                    self._on_telemetry(message)
                except Exception:  # one bad refresh must not end the page's updates
                    log.exception("could not show telemetry frame %s", message.get("frame"))
                if self._closing.is_set():
                    return

    def _on_telemetry(self, message: dict[str, Any]) -> None:
        self.state = message
        announced = message.get("step_limits_id")
        if announced is not None and announced != self._limits_announced:
            self._limits_announced = announced
            self._fetch.set()  # the fetcher asks; this thread never waits on the robot
        if not message.get("fallen"):
            self.fallen = False  # stood up again (a reset from here or from anyone)
        elif not self.fallen:
            self.fallen = True
            self.on_notice(
                "The robot fell",
                "It lies on the floor. A simulated robot gets up by itself (its get-up motions); "
                "press Reset to stand it up by hand.",
                "orange",
            )
        self.on_telemetry(message)

    # -- what telemetry says has changed ----------------------------------------------------------

    def _fetch_loop(self) -> None:
        while not self._closing.is_set():
            self._fetch.wait(SYNC_PERIOD)
            self._fetch.clear()
            if self._closing.is_set():
                return
            try:
                self.fetch()
            except Exception:  # a reply the studio cannot read: say so, keep following
                log.exception("could not follow the robot's gait and step limits")

    def fetch(self) -> None:
        """Ask the robot for the step limits it announced, if they are new, for its gait
        (when the limits changed, as at a gait switch, or `SYNC_PERIOD` after the last time),
        and for its list of gaits while the page has none from this connection."""
        client = self.client
        if client is None or not self.connected:
            return
        announced = self._limits_announced
        known = self.step_limits.id if self.step_limits is not None else None
        new_limits = known is None or (announced is not None and announced != known)
        now = time.monotonic()
        with contextlib.suppress(RobotError, ConnectionError, TimeoutError, OSError):
            if new_limits or now - self._synced >= SYNC_PERIOD:
                self._synced = now
                self._sync(client)
            if new_limits:
                self.step_limits = RobotStepLimits.from_reply(client.get_step_limits())
                self.on_step_limits(self.step_limits)
        if not self._gait_names_known:
            names = self.gait_names()
            if names is not None:
                self.on_gait_names(names)

    def _sync(self, client: RobotClient) -> None:
        """Follow gait changes made by anyone else (another studio, a script)."""
        gait = Gait.model_validate(client.get_state()["gait_parameters"])
        if gait != self.gait:
            self._accepted(gait)
