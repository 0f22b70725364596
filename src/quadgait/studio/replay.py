"""How does the studio show a recording? As a robot that plays the recording back.

`ReplaySession` has `Session`'s interface (its attributes and callbacks), so the studio's page
works on a recording as it does on a robot: `on_telemetry` receives telemetry-shaped messages
built from the recording's rows (`telemetry_at`), `on_gait` the gait in force whenever the
playback passes a gait change. Nothing is sent anywhere: the recording is read only (a command,
a gait change or an action is ignored), and no robot is started.

A playback clock on its own thread moves the time at `speed` × real time while playing, and
sends one message per `TELEMETRY_RATE` tick. A jump (the scrubber moved, a step of one frame, a
change of direction) is done on that thread too, never on the page's callback: it reports
`on_seek(history)`, the messages of the time before it (as telemetry would have brought
them), so that the page redraws its plots and traces for that moment, then the message at it.

The figures need the step limits the robot would send: here they are computed from the
recorded gait (`quadgait.feasibility.step_limits`), once per gait, on the figures' thread.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from quadgait import gait as gait_module
from quadgait import robots
from quadgait.feasibility import StepLimits, step_limits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.record import GaitChange, RecordedRun
from quadgait.studio.session import TELEMETRY_RATE, Outbox, Refusal, same_gait

log = logging.getLogger("quadgait.studio")

SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)
"""The playback speeds offered (× real time)."""
SEEK_HISTORY = 120.0
"""Seconds of recording before a jump that the page is given to redraw its paths and plots."""


def _ignore(*_: Any) -> None:
    pass


def _listed(values: np.ndarray) -> list[float] | None:
    """A row of numbers for a message, None where the recording lacks it (NaN)."""
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).all():
        return None
    return [float(value) for value in values.ravel()]


def clock_phases(run: RecordedRun, gaits: list[tuple[float, Gait]]) -> np.ndarray:
    """The gait clock's phase (periods, 0–1) at each row: time walked through each gait's
    period since the recording's start (the clock before it is not recorded: 0 there)."""
    if not gaits or len(run) == 0:
        return np.zeros(len(run))
    changes = np.array([at for at, _ in gaits])
    periods = np.array([gait.period for _, gait in gaits])
    period = periods[np.maximum(np.searchsorted(changes, run.time, side="right") - 1, 0)]
    steps = np.diff(run.time, prepend=run.time[0]) / period
    return np.cumsum(steps) % 1.0


def telemetry_at(run: RecordedRun, row: int, gait: Gait, phase: float = 0.0) -> dict[str, Any]:
    """Row `row` of a recording as the robot's telemetry message would have it
    (docs/protocol.md). A torso the recording lacks (a robot without a pose) is the body
    standing at the origin at the gait's height, so that its joints can still be drawn."""
    torso = _listed(run.torso[row])
    if torso is None:
        torso = [0.0, 0.0, 0.5 * (gait.front_height + gait.back_height), 1.0, 0.0, 0.0, 0.0]
    scale = float(run.scale[row]) if np.isfinite(run.scale[row]) else 1.0
    return {
        "type": "telemetry",
        "frame": int(run.frame_index[row]),
        "time": float(run.time[row]),
        "phase": float(phase),
        "targets": _listed(run.targets[row]),
        "joints": _listed(run.joints[row]),
        "torso": torso,
        "contacts": [bool(value) for value in run.contacts[row]],
        "joint_speeds": _listed(run.speeds[row]),
        "torques": _listed(run.torques[row]),
        "command": _listed(run.commanded[row]) or [0.0, 0.0, 0.0],
        "applied": _listed(run.applied[row]) or [0.0, 0.0, 0.0],
        "odometry": _listed(run.odometry[row]),
        "measured": None,  # measured here from the poses, as for a robot that sends none
        "clipped": scale < 1.0 - 1e-9,
        "scale": scale,
        "fallen": False,
        "gait": gait.name,
        "recording": None,
        "timing": {
            "compute": float(run.compute[row]) if np.isfinite(run.compute[row]) else None,
            "late": bool(run.late[row]),
            "overruns": int(run.overruns[row]),
        },
    }


def loaded_gaits(gaits: list[tuple[float, Gait]]) -> list[Gait]:
    """For each recorded gait change, the gait as loaded that it is compared with to say
    "modified", as the studio does live (`Session.modified`): a change to a new name is a load;
    one that keeps the name changes that load. The first is compared with the shipped gait of
    its name where there is one (the robot may have walked it changed before the recording began).
    """
    loaded: list[Gait] = []
    for index, (_, gait) in enumerate(gaits):
        if index and gait.name == gaits[index - 1][1].name:
            loaded.append(loaded[-1])
            continue
        shipped = None
        if index == 0:
            with contextlib.suppress(ValueError):  # saved on the robot, or a file's: not shipped
                shipped = gait_module.preset(gait.name)
        loaded.append(shipped or gait)
    return loaded


class ReplaySession:
    """A recording played back with `Session`'s interface; `start` begins its clock.

    `time` is the moment shown (s, the recording's clock), `playing` and `speed` (× real time)
    the playback; `play`, `pause`, `seek`, `step` and `set_speed` may be called from any thread.
    """

    def __init__(self, run: RecordedRun, rate: float = TELEMETRY_RATE) -> None:
        if len(run) == 0:
            raise ValueError(f"{run.path}: no motion frame to replay")
        if not run.settings.get("robot"):
            raise ValueError(f"{run.path}: the recording names no robot to draw")
        self.run = run
        self.path = run.path
        self.rate = rate
        self.robot = robots.load(run.settings["robot"])
        self.gaits = self._gaits(run, self.robot)
        self.loaded_gaits = loaded_gaits(self.gaits)
        self.phases = clock_phases(run, self.gaits)
        self.gait = self.gaits[0][1]
        self.info: dict[str, Any] = {"robot": self.robot.name, "gait": self.gait.model_dump()}
        self.loaded = self.loaded_gaits[0]
        self.address = ("recording", 0)
        self.command = (0.0, 0.0, 0.0)  # the recorded command at the time shown
        self.driven = True  # no "to walk, press W" hint: nothing walks here
        self.state: dict[str, Any] = {}
        self.step_limits = None
        self.connected = True
        self.fallen = False
        self.refusal: Refusal | None = None
        self.outbox = Outbox()  # the controls are disabled; whatever lands here stays here
        self.on_gait: Callable[[Gait, bool], None] = _ignore
        self.on_rejection: Callable[[Refusal], None] = _ignore
        self.on_telemetry: Callable[[dict[str, Any]], None] = _ignore
        self.on_step_limits: Callable[..., None] = _ignore
        self.on_connection: Callable[[bool], None] = _ignore
        self.on_done: Callable[[str, Any], None] = _ignore
        self.on_notice: Callable[..., None] = _ignore
        self.on_seek: Callable[[list[dict[str, Any]]], None] = _ignore
        self.on_playback: Callable[[], None] = _ignore  # played, paused, or a new speed
        self.time = float(run.time[0])
        self.playing = False
        self.speed = 1.0
        self._jump: float | None = self.time  # a jump waiting for the clock (the first pose)
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._closing = threading.Event()
        self._limits: dict[str, StepLimits] = {}
        self._limits_lock = threading.Lock()
        self._thread = threading.Thread(target=self._loop, name="studio-replay", daemon=True)

    @staticmethod
    def _gaits(run: RecordedRun, robot: robots.Robot) -> list[tuple[float, Gait]]:
        """(time, gait) of each recorded change; a recording with none shows the robot's
        default gait (the readout says it was not recorded)."""
        changes = run.gaits or []
        if not changes:
            fallback = gait_module.resolve(robot.default_gait, robot)
            return [(float(run.time[0]), fallback)]
        return [(change.time, Gait.model_validate(change.parameters)) for change in changes]

    # -- Session's interface ---------------------------------------------------------------------

    @property
    def modified(self) -> bool:
        """Whether the gait in force was changed from the gait as loaded (`loaded_gaits`)."""
        return not same_gait(self.gait, self.loaded)

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._closing.set()
        self._wake.set()
        if self._thread.is_alive():
            self._thread.join(timeout=3.0)

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """A recording walks as it was recorded: no command reaches it."""

    def current_refusal(self, now: float | None = None) -> Refusal | None:
        return None

    def motion_names(self) -> list[str]:
        """A recording plays no motion on request: none to offer."""
        return []

    def gait_names(self) -> dict[str, Any]:
        """The gaits the recording walks, as a robot's `list_gaits` reply would list them."""
        names = list(dict.fromkeys(gait.name for _, gait in self.gaits))
        return {
            "shipped": [],
            "saved": [],
            "gaits": [{"name": name, "walkable": True} for name in names],
        }

    def settled_step_limits(self) -> StepLimits | None:
        """The step limits of the gait in force, computed here (no robot sends them)."""
        gait = self.gait
        key = gait.model_dump_json()
        with self._limits_lock:
            if key not in self._limits:
                self._limits[key] = step_limits(self.robot, GaitArrays.of(self.robot, [gait]))
            return self._limits[key]

    # -- the playback ----------------------------------------------------------------------------

    @property
    def start_time(self) -> float:
        return float(self.run.time[0])

    @property
    def end_time(self) -> float:
        return float(self.run.time[-1])

    @property
    def frame(self) -> float:
        """The motion frame, s (the recorded robot's)."""
        frame = self.run.settings.get("frame")
        if frame:
            return float(frame)
        return float(np.median(np.diff(self.run.time))) if len(self.run) > 1 else 0.008

    def row(self) -> int:
        """The recording's row in force at the time shown."""
        return self.run.at(self.time)

    def change_at(self, at: float) -> GaitChange | None:
        return self.run.gait_at(at)

    def play(self) -> None:
        with self._lock:
            if self.time >= self.end_time:  # at the end: play again from the start
                self._jump = self.start_time
            self.playing = True
        self._wake.set()

    def pause(self) -> None:
        with self._lock:
            self.playing = False
        self._wake.set()

    def set_speed(self, speed: float) -> None:
        self.speed = float(speed)
        self._wake.set()

    def seek(self, at: float) -> None:
        """Show the moment `at` (s): the playback jumps there (and keeps playing if it was)."""
        with self._lock:
            self._jump = float(np.clip(at, self.start_time, self.end_time))
        self._wake.set()

    def step(self, frames: int) -> None:
        """Pause and move `frames` recorded frames on (back if negative)."""
        with self._lock:
            self.playing = False
            at = self._jump if self._jump is not None else self.time
            row = int(np.clip(self.run.at(at) + frames, 0, len(self.run) - 1))
            self._jump = float(self.run.time[row])
        self._wake.set()

    def _loop(self) -> None:
        tick = 1.0 / self.rate
        last = time.monotonic()
        told = (self.playing, self.speed)
        while not self._closing.is_set():
            self._wake.wait(tick)
            self._wake.clear()
            if self._closing.is_set():
                return
            now = time.monotonic()
            elapsed, last = now - last, now
            with self._lock:
                jump, self._jump = self._jump, None
                playback, told = told != (self.playing, self.speed), (self.playing, self.speed)
                moving = jump is not None or self.playing
                if jump is not None:
                    self.time = jump
                elif self.playing:
                    self.time = min(self.time + elapsed * self.speed, self.end_time)
                    if self.time >= self.end_time:  # the end: stop there (said next tick)
                        self.playing = False
                        self._wake.set()
                shown = self.time
            try:
                if playback:
                    self.on_playback()
                if moving:
                    self._show(shown, jumped=jump is not None)
            except Exception:  # one bad frame must not end the playback
                log.exception("could not replay %.3f s", shown)

    def _change_at(self, at: float) -> int:
        """The index of the gait change in force at `at` (s) in `gaits`."""
        changes = np.array([change for change, _ in self.gaits])
        return max(0, int(np.searchsorted(changes, at + 1e-12, side="right")) - 1)

    def _gait_at(self, at: float) -> Gait:
        return self.gaits[self._change_at(at)][1]

    def _message(self, row: int) -> dict[str, Any]:
        at = float(self.run.time[row])
        return telemetry_at(self.run, row, self._gait_at(at), self.phases[row])

    def _show(self, at: float, jumped: bool) -> None:
        change = self._change_at(at)
        gait = self.gaits[change][1]
        if gait != self.gait:
            self.gait, self.loaded = gait, self.loaded_gaits[change]
            self.on_gait(gait, True)
        row = self.run.at(at)
        message = self._message(row)
        if jumped:
            self.on_seek(self.history(at))
        self.state = message
        # The command asked for then, to mm/s and mrad/s: the figures draw it (a ramp's every
        # frame would redraw them for nothing).
        self.command = tuple(round(value, 3) for value in message["command"])
        self.on_telemetry(message)

    def history(self, at: float) -> list[dict[str, Any]]:
        """The messages telemetry would have brought before `at` (over `SEEK_HISTORY` s, at
        the telemetry rate), oldest first, `at`'s own row excluded."""
        times = self.run.time
        first = max(times[0], at - SEEK_HISTORY)
        moments = np.arange(first, at, 1.0 / self.rate)
        rows = np.unique(np.searchsorted(times, moments, side="right") - 1)
        rows = rows[(rows >= 0) & (rows < self.run.at(at))]
        return [self._message(int(row)) for row in rows]
