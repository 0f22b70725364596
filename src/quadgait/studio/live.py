"""How is the walk going? Measured speed, body attitude and servo use from telemetry.

`LiveData` keeps the last seconds of telemetry and derives what the studio's live plots show:

* measured speed — the torso's velocity in its heading frame over the last whole gait periods
  (so the stride's sway cancels), as the robot measured it every frame (telemetry's
  `measured`), or, from a robot that does not send it, measured here from the poses the
  telemetry carries with the same `quadgait.measure.BodyTrack`; next to the applied command;
* roll and pitch of the torso, degrees;
* servo use — the largest joint speed as a fraction of the joints' speed limits, and the
  largest servo torque as a fraction of the stall torque, in percent.

Everything comes from the robot's own measurements (simulation: the MuJoCo body), never from
the command.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from quadgait import measure
from quadgait.posture import yaw_roll_pitch
from quadgait.robots import Robot
from quadgait.studio.page_script import run_on_every_page

HISTORY_SECONDS = 10.0
PLOTS: tuple[tuple[str, float, tuple[tuple[str, str, str, bool], ...], dict | float], ...] = (
    (
        "speed m/s: applied (dashed) vs measured",
        1.8,
        (
            ("applied_vx", "vx applied", "#1f77b4", True),
            ("measured_vx", "vx measured", "#1f77b4", False),
            ("applied_vy", "vy applied", "#d62728", True),
            ("measured_vy", "vy measured", "#d62728", False),
        ),
        0.1,
    ),
    (
        "turning rad/s: applied vs measured",
        2.2,
        (
            ("applied_wz", "wz applied", "#2ca02c", True),
            ("measured_wz", "wz measured", "#2ca02c", False),
        ),
        0.5,
    ),
    (
        "body roll and pitch, degrees",
        2.2,
        (("roll", "roll °", "#9467bd", False), ("pitch", "pitch °", "#ff7f0e", False)),
        2.0,
    ),
    (
        "servo use, worst joint: % of speed limit, % of stall torque",
        2.2,
        (
            ("speed_use", "speed %", "#17becf", False),
            ("torque_use", "torque %", "#8c564b", False),
        ),
        {"auto": False, "range": [0, 110]},
    ),
)
"""The live plots: title, aspect, (column, label, colour, dashed) per line, and the y scale:
fixed (a uPlot scale), or a number: the least the scale spans either side of zero, wider as the
data needs (uPlot's auto scale drew a robot at rest, all zeros, on 0 to 100 m/s)."""
PADDING = (10, 24, 0, 0)
"""px above, right of, below and left of each chart: above, room for the half of a y label that
sits at the top of the scale (viser's default, 0 px, cuts it)."""
AXES_SCRIPT = """(() => {
  if (window.quadgaitChartAxes) return;  // once a page (viser sends it again on a reconnect)
  window.quadgaitChartAxes = true;
  setInterval(() => {
    const charts = (window.__viserTestpoints || {}).uplots || {};
    for (const { chart } of Object.values(charts)) {
      const unmeasured = chart.axes.some((axis) => axis.show && axis._show && axis._found
        && axis._found[1] === 0);
      if (chart.width > 0 && chart.height > 0 && unmeasured) chart.redraw(false, true);
    }
  }, 500);
})();"""
"""Draw a live chart's axes when it is first shown. viser builds a chart when its tab opens,
0 px wide, and sizes it a moment later; uPlot lays out the axes for the new size in a queued
step, which the redraw that uplot-react makes for new data in the same tick cancels
(`uPlot.redraw` sets `shouldConvergeSize` to its `recalcAxes`, false). Then the axes keep the
layout of a 0 px chart, which draws no grid and no tick labels until the next resize: a
newcomer's first look at the Live tab showed four charts without axes in 4 of 5 pages. Twice a
second the page lays out again the axes of any chart shown with that layout. It finds the
charts through viser's test hook (`__viserTestpoints.uplots`); without it, it does nothing."""
SPEED_WINDOW = 0.5
"""Seconds of torso motion averaged into one measured speed (a trot's stroke is 0.3–0.5 s)."""


@dataclass(frozen=True)
class Sample:
    time: float
    applied: tuple[float, float, float]
    measured: tuple[float, float, float]
    roll: float  # degrees
    pitch: float
    speed_use: float  # percent of the speed limit, worst joint
    torque_use: float  # percent of the stall torque, worst joint


class LiveData:
    """Telemetry in, derived samples out (a bounded history)."""

    def __init__(
        self, robot: Robot, history: float = HISTORY_SECONDS, window: float = SPEED_WINDOW
    ) -> None:
        self.robot = robot
        self.history = history
        self.track = measure.BodyTrack(window)
        self.samples: deque[Sample] = deque()
        self._cached: tuple[tuple, np.ndarray] = ((), np.zeros((0, len(COLUMNS))))

    def clear(self) -> None:
        self.samples.clear()
        self.track.clear()

    def add(self, telemetry: dict) -> Sample | None:
        """Take one telemetry message; returns its sample (None without a torso pose)."""
        torso = telemetry.get("torso")
        if torso is None:
            return None
        time = float(telemetry["time"])
        torso = np.asarray(torso, dtype=float)
        if self.samples and time < self.samples[-1].time:
            self.samples.clear()  # the robot was reset or restarted: its clock began again
        if not self.track.add(time, torso):
            return None  # no frame ran since (a fallen robot stops its clock)
        _, roll, pitch = (float(angle) for angle in yaw_roll_pitch(torso[3:7]))
        speed_use, torque_use = measure.servo_use(
            _array(telemetry.get("joint_speeds")), _array(telemetry.get("torques")), self.robot
        )
        sample = Sample(
            time,
            tuple(float(v) for v in telemetry["applied"]),
            self._measured(telemetry),
            float(np.degrees(roll)),
            float(np.degrees(pitch)),
            speed_use,
            torque_use,
        )
        self.samples.append(sample)
        while self.samples[0].time < time - self.history:
            self.samples.popleft()
        return sample

    def _measured(self, telemetry: dict) -> tuple[float, float, float]:
        """The robot's own measurement where it sends one (it sees every frame); else the
        same measurement of the poses the telemetry carried."""
        measured = telemetry.get("measured")
        if measured is not None:
            return tuple(float(value) for value in measured)
        return self.track.velocity() or (0.0, 0.0, 0.0)

    def fit_to_period(self, period: float, least: float = 0.8) -> None:
        """Average over whole gait periods (at least `least` s): the stride's sway cancels."""
        self.track.fit_to_period(period, least)

    def series(self, *names: str) -> tuple[np.ndarray, ...]:
        """Time (s, relative to the newest sample) and the named columns, for a plot.

        Names: applied_vx, applied_vy, applied_wz, measured_vx, ..., roll, pitch,
        speed_use, torque_use.
        """
        table = self._table()
        if not len(table):
            return (np.zeros(0),) * (len(names) + 1)
        time = table[:, 0] - table[-1, 0]
        return (time, *(table[:, COLUMNS.index(name)] for name in names))

    def _table(self) -> np.ndarray:
        """The samples as one array (n, len(COLUMNS)), made once for each new sample: the
        live plots take a few columns each, several times a second."""
        key = (len(self.samples), self.samples[-1].time if self.samples else None)
        if self._cached[0] != key:
            rows = [(s.time, *s.applied, *s.measured, s.roll, s.pitch, s.speed_use, s.torque_use)
                    for s in self.samples]  # fmt: skip
            self._cached = (key, np.array(rows, dtype=float).reshape(-1, len(COLUMNS)))
        return self._cached[1]


COLUMNS = (
    "time",
    *(f"applied_{axis}" for axis in ("vx", "vy", "wz")),
    *(f"measured_{axis}" for axis in ("vx", "vy", "wz")),
    "roll",
    "pitch",
    "speed_use",
    "torque_use",
)
"""The columns of `LiveData`'s table, in the order of `Sample`'s fields."""


def _array(values) -> np.ndarray:
    """Telemetry's joint values, or zeros where the robot does not measure them."""
    return np.zeros(12) if values is None else np.asarray(values, dtype=float)


class LivePlots:
    """The Live tab: one uPlot chart per entry of `PLOTS`, redrawn from a `LiveData`."""

    def __init__(self, gui, live: LiveData) -> None:
        import viser.uplot as uplot

        self.live = live
        self._charts = []
        for title, aspect, lines, y_scale in PLOTS:
            series = [uplot.Series(label="s")]
            for _, label, colour, dashed in lines:
                style: dict = {"label": label, "stroke": colour, "width": 2}
                if dashed:
                    style["dash"] = [6, 4]
                series.append(uplot.Series(**style))
            # A fixed time window: viser keeps an auto x scale's window relative to the data,
            # and a chart hidden in another tab (width 0) has no window, so it came back
            # showing 0 to 1 s, past the newest sample.
            scales: dict = {"x": {"time": False, "range": [-live.history, 0.0]}}
            scales["y"] = y_scale if isinstance(y_scale, dict) else _at_least(y_scale)
            chart = gui.add_uplot(
                (np.zeros(2),) * len(series), tuple(series), title=title, scales=scales,
                aspect=aspect, padding=PADDING,
            )  # fmt: skip
            self._charts.append((chart, tuple(column for column, *_ in lines)))
        run_on_every_page(gui, AXES_SCRIPT)

    def draw(self) -> None:
        if len(self.live.samples) < 2:
            return
        for chart, columns in self._charts:
            chart.data = self.live.series(*columns)


def _at_least(span: float) -> dict:
    """A y scale that follows the data but never spans less than -`span` to `span` (uPlot's soft
    limits, mode 1: kept while the data lies within them)."""
    return {
        "auto": True,
        "range": {
            "min": {"soft": -span, "mode": 1, "pad": 0.1},
            "max": {"soft": span, "mode": 1, "pad": 0.1},
        },
    }
