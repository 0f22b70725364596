"""When are the studio's figures drawn? The Figures and Stroke tabs, kept up with the robot's gait.

`FigurePanel` shows the paper's Figs. 3, 2 and 7 (`figures`) for the robot's gait and the walk
command, and the step-limit regions on the 3D floor. Step limits cost about 90 ms of Python,
so a change is drawn on a worker thread, once it has rested `FIGURE_DELAY` seconds; only the
timing figure's clock mark moves with telemetry.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import plotly.graph_objects as go
import viser

from quadgait import plots
from quadgait.feasibility import StepLimits, step_limits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import Robot
from quadgait.studio import figures
from quadgait.studio.scene import StepRegions

log = logging.getLogger("quadgait.studio")

FIGURE_DELAY = 0.15
"""Seconds a change waits before its figures are drawn (~90 ms of Python with step limits)."""


class FigurePanel:
    """The timing and step figures (tab Figures) and the stroke figure (tab Stroke) in `panel`,
    and `regions` on the floor.

    Each tab holds no more than fits a 720 px high window, so the step figure is seen whole.
    `now()` gives what to draw: the robot's gait and the walk command (m/s, m/s, rad/s).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        panel: viser.PanelHandle,
        robot: Robot,
        regions: StepRegions,
        now: Callable[[], tuple[Gait, tuple[float, float, float]]],
    ) -> None:
        self.robot, self.regions, self._now = robot, regions, now
        # The gait the figures were last drawn for, its arrays and step limits.
        self._drawn: tuple[Gait, GaitArrays, StepLimits] | None = None
        self._closing = threading.Event()
        self._due = threading.Event()
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="studio-figures")
        # viser's aspect is height / width here (the figure's own height is ignored).
        self._timing_figure = figures.timing(now()[0])
        with panel.add_tab("Figures", viser.Icon.CHART_LINE):
            self.timing_plot = gui.add_plotly(self._timing_figure, aspect=0.5)
            self.steps_plot = gui.add_plotly(go.Figure(), aspect=1.0)
        with panel.add_tab("Stroke", viser.Icon.CHART_DOTS):
            self.stroke_plot = gui.add_plotly(go.Figure(), aspect=0.65)

    def mark_phase(self, phase: float) -> None:
        """Move the timing figure's clock mark to the gait clock's `phase` (periods)."""
        self.timing_plot.figure = figures.mark_phase(self._timing_figure, phase)

    def request(self) -> None:
        """Redraw the stroke and step figures soon (coalesced: at most one redraw queued)."""
        if self._due.is_set():
            return
        self._due.set()
        self._worker.submit(self._draw)

    def close(self) -> None:
        self._closing.set()
        self._worker.shutdown(wait=False, cancel_futures=True)

    def _draw(self) -> None:
        # A slider dragged sends a run of changes: draw once it rests (the wait coalesces them).
        self._closing.wait(FIGURE_DELAY)
        self._due.clear()
        try:
            gait, command = self._now()
            command = np.array(command)
            if self._drawn is None or self._drawn[0] != gait:  # a new gait, not just a command
                arrays = GaitArrays.of(self.robot, [gait])
                self._drawn = (gait, arrays, step_limits(self.robot, arrays, directions=72))
                self._timing_figure = figures.timing(gait)
            _, arrays, limits = self._drawn
            vectors, commanded = None, None
            if np.any(command):  # the engine's own path for this command (a few tens of ms)
                vectors = plots.scaled_strokes(arrays, limits, command)[0]
                commanded = plots.commanded_stroke(self.robot, gait, command)
            self.stroke_plot.figure = figures.stroke(
                gait, self.robot, vectors, limits=limits, commanded=commanded
            )
            shown = command if np.any(command) else None  # standing: no command to draw
            self.steps_plot.figure = figures.steps(gait, self.robot, limits, shown, commanded)
            self.regions.set_outlines(plots.step_outlines(arrays, limits) / 1000.0)
        except Exception:  # a figure must never take the studio down
            log.exception("could not draw the figures")
