"""When are the studio's figures drawn? The Figures and Stroke tabs, kept up with the robot's gait.

`FigurePanel` shows the paper's Figs. 3, 2 and 7 (`figures`) for the robot's gait, the walk
command and the step limits the robot computed (the session fetches them; the studio never
computes them), and the step-limit regions on the 3D floor. Each figure is rebuilt only when
what it shows changed (`figure_inputs`): the timing figure with the timing fields, the stroke
figure with the stroke fields, the step figure with the stroke centres, and both of these with
the step limits and the command. A change is drawn on a worker thread once it has rested
`FIGURE_DELAY` seconds; only the timing figure's clock mark moves with telemetry, cheaply.
"""

from __future__ import annotations

import hashlib
import json
import logging
import threading
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser

from quadgait import plots
from quadgait.feasibility import StepLimits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import Robot
from quadgait.studio import figures
from quadgait.studio.scene import StepRegions

log = logging.getLogger("quadgait.studio")

FIGURE_DELAY = 0.15
"""Seconds a change waits before its figures are drawn (a dragged slider sends a run of them)."""

TIMING_FIELDS = frozenset({"name", "power_ratio", "left_right_phase", "diagonal_phase", "period"})
"""What the timing figure shows of a gait: each leg's swing and stance, and its title."""
CENTRE_FIELDS = frozenset({"front_foot", "back_foot", "front_height", "back_height"})
"""What places the stroke centres (the posture): the step regions are drawn around them."""
STROKE_FIELDS = CENTRE_FIELDS | {
    "name",
    "power_ratio",
    "stroke",
    "front_lift",
    "back_lift",
    "swing_rise",
    "swing_fall",
    "swing_lead",
}
"""What the stroke figure shows of a gait while the robot stands: the designed paw paths (for
an example stroke sized by the step limits), its axes and its title."""
STEP_FIELDS = CENTRE_FIELDS | {"name"}
"""What the step figure shows of a gait while the robot stands: the stroke centres, the title."""


def figure_inputs(
    gait: Gait, command: tuple[float, float, float], limits: StepLimits | None
) -> dict[str, Any]:
    """What each figure shows, as a key per figure: a figure whose key is unchanged since it
    was drawn needs no rebuild. Figures that need step limits have no key without them.

    With a walk command the stroke and step figures show the engine's own path for it, which
    depends on every field the engine walks with (the description alone is not shown).
    """
    walking = any(command)
    every = set(type(gait).model_fields) - {"description"}
    keys: dict[str, Any] = {"timing": gait.model_dump_json(include=set(TIMING_FIELDS))}
    if limits is not None:
        drawn = _fingerprint(limits)
        command = tuple(float(value) for value in command) if walking else None
        stroke_fields = every if walking else set(STROKE_FIELDS)
        step_fields = every if walking else set(STEP_FIELDS)
        keys["stroke"] = (gait.model_dump_json(include=stroke_fields), drawn, command)
        keys["steps"] = (gait.model_dump_json(include=step_fields), drawn, command)
        keys["regions"] = (gait.model_dump_json(include=set(CENTRE_FIELDS)), drawn)
    return keys


def _fingerprint(limits: StepLimits) -> str:
    digest = hashlib.blake2b(np.ascontiguousarray(limits.directions).tobytes(), digest_size=16)
    digest.update(np.ascontiguousarray(limits.length).tobytes())
    return digest.hexdigest()


class TimingMark:
    """The timing figure as JSON, with the clock mark put in without plotly: moving the mark
    several times a second must cost next to nothing (viser's figure setter serialises the
    whole figure through plotly, 1–2 ms, tens of ms on a busy machine)."""

    def __init__(self, figure: go.Figure) -> None:
        self.figure = json.loads(figure.to_json())

    def json(self, phase: float) -> str:
        self.figure["layout"]["shapes"] = figures.phase_marks(phase)
        return json.dumps(self.figure)


class FigurePanel:
    """The timing and step figures (tab Figures) and the stroke figure (tab Stroke) in `panel`,
    and `regions` on the floor.

    Each tab holds no more than fits a 720 px high window, so the step figure is seen whole.
    `now()` gives what to draw: the robot's gait, the walk command (m/s, m/s, rad/s), and the
    robot's step limits (None until it sent them, or while its gait's own are on their way: the
    figures that draw them wait). `rebuilds` counts each figure's rebuilds.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        panel: viser.PanelHandle,
        robot: Robot,
        regions: StepRegions,
        now: Callable[[], tuple[Gait, tuple[float, float, float], StepLimits | None]],
    ) -> None:
        self.robot, self.regions, self._now = robot, regions, now
        self.rebuilds: Counter[str] = Counter()
        self._drawn: dict[str, Any] = {}  # figure -> the key it was last drawn for
        self._closing = threading.Event()
        self._due = threading.Event()
        self._lock = threading.Lock()  # one drawing at a time (the worker, or a test)
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="studio-figures")
        gait = now()[0]
        timing = figures.timing(gait)
        self._drawn["timing"] = figure_inputs(gait, (0.0, 0.0, 0.0), None)["timing"]
        self._mark = TimingMark(timing)
        self._phase = 0.0  # the clock mark's last place
        # viser's aspect is height / width here (the figure's own height is ignored).
        with panel.add_tab("Figures", viser.Icon.CHART_LINE):
            self.timing_plot = gui.add_plotly(timing, aspect=0.5)
            self.steps_plot = gui.add_plotly(go.Figure(), aspect=1.0)
        with panel.add_tab("Stroke", viser.Icon.CHART_DOTS):
            self.stroke_plot = gui.add_plotly(go.Figure(), aspect=0.65)

    def mark_phase(self, phase: float) -> None:
        """Move the timing figure's clock mark to the gait clock's `phase` (periods)."""
        # The figure's JSON is what viser sends; its `figure` stays the unmarked one.
        if abs(phase - self._phase) < 1e-4:
            return  # a robot standing still: the page has this mark (a redraw costs it)
        self._phase = phase
        self.timing_plot._plotly_json_str = self._mark.json(phase)

    def request(self) -> None:
        """Redraw what changed soon (coalesced: at most one redraw queued)."""
        if self._due.is_set():
            return
        self._due.set()
        self._worker.submit(self._draw_soon)

    def close(self) -> None:
        self._closing.set()
        self._worker.shutdown(wait=False, cancel_futures=True)

    def _draw_soon(self) -> None:
        # A slider dragged sends a run of changes: draw once it rests (the wait coalesces them).
        self._closing.wait(FIGURE_DELAY)
        self._due.clear()
        try:
            settled = self.draw()
        except Exception:  # a figure must never take the studio down
            log.exception("could not draw the figures")
            return
        if not settled and not self._closing.is_set():
            # Right after a gait change the robot's limits are not yet the new gait's: look
            # again until they are, so that no figure stays on the previous gait's limits
            # (the request that announced them may have come while this one was queued).
            self.request()

    def draw(self) -> bool:
        """Rebuild each figure whose inputs changed since it was drawn (`figure_inputs`).
        Whether the step limits were settled (False: the figures that need them wait)."""
        with self._lock:
            gait, command, limits = self._now()
            keys = figure_inputs(gait, command, limits)
            changed = {name for name, key in keys.items() if self._drawn.get(name) != key}
            if "timing" in changed:
                timing = figures.timing(gait)
                self._mark = TimingMark(timing)
                self.timing_plot.figure = timing
                # The mark where it was (a paused replay sends no more).
                self.timing_plot._plotly_json_str = self._mark.json(self._phase)
            if changed & {"stroke", "steps", "regions"}:
                self._draw_limits(gait, np.array(command), limits, changed)
            self._drawn.update((name, keys[name]) for name in changed)
            self.rebuilds.update(changed)
            return limits is not None

    def _draw_limits(
        self, gait: Gait, command: np.ndarray, limits: StepLimits, changed: set[str]
    ) -> None:
        arrays = GaitArrays.of(self.robot, [gait])
        vectors, commanded = None, None
        if np.any(command) and changed & {"stroke", "steps"}:
            # The engine's own path for this command, with the robot's limits, for both figures.
            vectors = plots.scaled_strokes(arrays, limits, command)[0]
            commanded = plots.commanded_stroke(self.robot, gait, command, limits=limits)
        if "stroke" in changed:
            self.stroke_plot.figure = figures.stroke(
                gait, self.robot, vectors, limits=limits, commanded=commanded
            )
        if "steps" in changed:
            shown = command if np.any(command) else None  # standing: no command to draw
            self.steps_plot.figure = figures.steps(gait, self.robot, limits, shown, commanded)
        if "regions" in changed:
            self.regions.set_outlines(plots.step_outlines(arrays, limits) / 1000.0)
