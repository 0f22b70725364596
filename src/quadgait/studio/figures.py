"""What do the paper's figures look like in the browser? Plotly versions for the studio's panel.

* `timing` — Fig. 3: each leg's swing (raised) and stance over two periods, with the clock.
* `stroke` — Fig. 2: each leg's paw path from the side, front and rear legs side by side, and
  the path the engine commands where the servo rate limit makes it depart.
* `steps`  — Fig. 7: each leg's maximum step seen from above, with the command's strokes and
  the commanded paw paths.

The data come from `quadgait.plots`, which draws the same figures with matplotlib; here is only
the drawing, sized for a side panel about 400 px wide. Every figure serialises with `to_json`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import plotly.graph_objects as go

from quadgait import plots
from quadgait.feasibility import StepLimits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import LEG_NAMES, Robot

TIMING_SAMPLES = 200
"""Samples per period of the timing figure: few, because it is re-sent several times a second."""
TIMING_PERIODS = 2
RAISE = 0.6
"""How far a leg's row rises while its paw is in the air (rows are 1 apart)."""
MARKER_COLOUR = "orange"
FONT_SIZE = 11
REAR_PANEL = {"xaxis": "x2", "yaxis": "y2"}
"""The stroke figure's right-hand panel, where the rear legs are drawn."""


def timing(gait: Gait, phase: float | None = None) -> go.Figure:
    """The paper's Fig. 3 over two periods: one row per leg, raised while the paw is in the air.

    `phase` (the gait clock, in periods) draws the present moment in each period; `mark_phase`
    moves it later without rebuilding the figure.
    """
    time, swing = plots.timing_rows(gait, TIMING_PERIODS, TIMING_SAMPLES)
    traces = []
    for row, name in enumerate(LEG_NAMES):
        level = 3 - row
        # A step curve needs only the points where the paw lands or lifts, and the two ends.
        changes = np.flatnonzero(np.diff(swing[row].astype(int))) + 1
        keep = np.concatenate(([0], changes, [len(time) - 1]))
        floor = {"x": [0.0, float(TIMING_PERIODS)], "y": [level, level], "line": {"width": 0}}
        traces.append(go.Scatter(floor, mode="lines", hoverinfo="skip", showlegend=False))
        traces.append(
            go.Scatter(
                x=time[keep],
                y=level + RAISE * swing[row, keep],
                mode="lines",
                line={"shape": "hv", "color": "black", "width": 1},
                fill="tonexty",  # down to the floor line just before
                fillcolor=plots.LEG_COLOURS[name],
                name=plots.LEG_LABELS[name],
                showlegend=False,
            )
        )
    layout = _layout(plots.timing_title(gait), 260, left=80)
    layout["xaxis"] = _AXIS | {
        "range": [0, TIMING_PERIODS],
        "title": {"text": "time (periods); raised: paw in the air"},
    }
    layout["yaxis"] = _AXIS | {
        "tickvals": [3, 2, 1, 0],
        "ticktext": [plots.LEG_LABELS[name] for name in LEG_NAMES],
        "range": [-0.2, 3 + RAISE + 0.2],
        "showgrid": False,
        "zeroline": False,
    }
    return mark_phase(go.Figure(traces, layout), phase)


def mark_phase(figure: go.Figure, phase: float | None) -> go.Figure:
    """Move the timing figure's marker to clock `phase` in each period (None: no marker).

    Cheap (under a millisecond), unlike building the figure anew (tens of ms, mostly plotly
    validating its template): the studio can move the clock several times a second.
    """
    figure.layout.shapes = [] if phase is None else phase_marks(phase)  # assigned: much faster
    return figure


def phase_marks(phase: float) -> list[dict[str, Any]]:
    """The timing figure's clock mark at `phase` (periods) in each period, as layout shapes."""
    return [
        {
            "type": "line",
            "x0": phase % 1.0 + k,
            "x1": phase % 1.0 + k,
            "y0": 0,
            "y1": 1,
            "yref": "paper",
            "line": {"color": MARKER_COLOUR, "width": 2},
        }
        for k in range(TIMING_PERIODS)
    ]


def stroke(
    gait: Gait,
    robot: Robot,
    vectors: np.ndarray | None = None,
    *,
    limits: StepLimits,
    commanded: plots.CommandedStroke | None = None,
) -> go.Figure:
    """The paper's Fig. 2: each leg's paw path from the side (mm), shoulder at x = 0.

    `vectors` (4, 2) m are the legs' stroke vectors, already scaled; with none, each leg takes a
    forward stroke of half its forward step limit. `limits` are the gait's step limits (the
    robot's: the studio does not compute them); they fix the axes. `commanded`
    (`plots.commanded_stroke` for the command of `vectors`) adds, dashed, each leg's commanded
    path that departs from the designed one by more than `plots.COMMANDED_SHOWN_FROM`.
    """
    arrays = GaitArrays.of(robot, [gait])
    example = vectors is None
    if example:
        vectors = plots.shown_vectors(robot, arrays, limits=limits)
    origins = plots.shoulder_origins(robot, arrays)
    traces = []
    for index, (name, path) in enumerate(plots.stroke_paths(gait, robot, vectors).items()):
        # Front legs in the left panel (axes x, y), rear legs in the right one (x2, y2).
        axes = {"xaxis": "x", "yaxis": "y"} if name in plots.FRONT_LEGS else REAR_PANEL
        colour, label = plots.LEG_COLOURS[name], plots.LEG_LABELS[name]
        traces.append(
            go.Scatter(
                x=path.path[:, 0],
                y=path.path[:, 2],
                mode="lines",
                line={"color": colour},
                name=label,
                legendgroup=name,
                **axes,
            )
        )
        traces.append(
            go.Scatter(
                x=[path.landing[0], path.leaving[0]],
                y=[path.landing[2], path.leaving[2]],
                mode="markers",
                marker={
                    "symbol": ["triangle-down", "triangle-up"],
                    "size": 10,
                    "color": colour,
                    "line": {"color": "black", "width": 1},
                },
                text=["landing", "leaving"],
                name=f"{label}: landing, leaving",
                legendgroup=name,
                showlegend=False,
                **axes,
            )
        )
        if commanded is not None and commanded.departure[index] > plots.COMMANDED_SHOWN_FROM:
            drawn = (commanded.path(index) - origins[index]) * 1000
            traces.append(_commanded_trace(name, drawn[:, 0], drawn[:, 2], traces, axes))
    title = f"{plots.stroke_title(gait)} (▼ landing, ▲ leaving)"
    if example:
        title += f"<br>{EXAMPLE_STROKE}"
    return go.Figure(traces, _stroke_layout(title, stroke_axes(robot, arrays, limits)))


EXAMPLE_STROKE = "example: a forward stroke of half the step limit (the robot stands)"
"""The stroke figure's second title line while there is no walk command to draw."""


def stroke_axes(robot: Robot, arrays: GaitArrays, limits: StepLimits) -> dict[str, list[float]]:
    """The stroke figure's fixed axes, mm: x of the front and the rear panel, z of both.

    From the gait's reach, not from the stroke drawn: x spans every landing and leaving point
    the step limits allow in any direction (from each leg's shoulder), z the floor up to the
    highest lift; so the axes hold still while the command changes.
    """
    reach = (
        plots.step_outlines(arrays, limits)[..., 0]
        - plots.shoulder_origins(robot, arrays)[:, :1] * 1000
    )
    floor = arrays.posture.neutral[0, :, 2] * 1000
    top = floor + arrays.lift[0] * 1000
    axes = {}
    for name, legs in (("front", [0, 1]), ("rear", [2, 3])):
        axes[name] = _padded(reach[legs].min(), reach[legs].max(), 0.2)
    axes["z"] = _padded(floor.min(), top.max(), 0.25)
    return axes


def _padded(low: float, high: float, share: float) -> list[float]:
    """[low, high] widened by `share` of its span and at least 2 mm on each side."""
    pad = max(share * (high - low), 2.0)
    return [float(low - pad), float(high + pad)]


def _stroke_layout(title: str, axes: dict[str, list[float]]) -> dict[str, Any]:
    layout = _layout(title, 300, top=72 if "<br>" in title else 50, legend=True)
    layout["legend"] |= {"y": 0, "yref": "container", "yanchor": "bottom"}  # as in `steps`
    layout["margin"]["b"] = 85  # the axis titles, and the legend's two rows
    # Two panels side by side sharing z; equal scale: each panel's x follows its own y. The
    # ranges are fixed; equal scale then shrinks a panel rather than change its range.
    axis_title = {"text": "x from the shoulder (mm)"}
    gap = 0.025
    fixed = {"autorange": False, "constrain": "domain"}
    layout["xaxis"] = (
        _AXIS
        | fixed
        | {
            "domain": [0, 0.5 - gap],
            "range": axes["front"],
            "scaleanchor": "y",
            "title": axis_title,
        }
    )
    layout["xaxis2"] = (
        _AXIS
        | fixed
        | {
            "domain": [0.5 + gap, 1],
            "range": axes["rear"],
            "scaleanchor": "y2",
            "title": axis_title,
        }
    )
    layout["yaxis"] = _AXIS | fixed | {"range": axes["z"], "title": {"text": "z (mm)"}}
    layout["yaxis2"] = (
        _AXIS
        | fixed
        | {
            "anchor": "x2",
            "matches": "y",
            "range": axes["z"],
            "showticklabels": False,
        }
    )
    layout["annotations"] = [
        {
            "text": title,
            "x": centre,
            "y": 1,
            "xref": "paper",
            "yref": "paper",
            "xanchor": "center",
            "yanchor": "bottom",
            "showarrow": False,
        }
        for title, centre in (("front legs", 0.25 - gap / 2), ("rear legs", 0.75 + gap / 2))
    ]
    return layout


def steps(
    gait: Gait,
    robot: Robot,
    limits: StepLimits,
    command: np.ndarray | None = None,
    commanded: plots.CommandedStroke | None = None,
) -> go.Figure:
    """The paper's Fig. 7 seen from above (x forward up, y left to the left), in mm.

    Each leg's landing-point reach for these `limits`, its stroke centre, the body, and with a
    `command` (vx, vy, wz) its stroke vectors scaled within the limits, from leaving to landing.
    `commanded` (`plots.commanded_stroke` for that command) adds each paw's commanded path,
    dashed.
    """
    arrays = GaitArrays.of(robot, [gait])
    traces = _reach_traces(robot, arrays, limits)
    scale = None
    if command is not None:
        vectors, scale = plots.scaled_strokes(arrays, limits, command)
        for index, (start, end) in enumerate(plots.stroke_segments(arrays, vectors)):
            traces.append(
                go.Scatter(
                    x=[start[1], end[1]],
                    y=[start[0], end[0]],
                    mode="lines+markers",
                    line={"color": "black", "width": 2.5},
                    marker={"symbol": "arrow", "angleref": "previous", "size": [0, 13]},
                    name="command strokes",
                    legendgroup="command",
                    showlegend=index == 0,
                )
            )
    if commanded is not None:
        for index, name in enumerate(LEG_NAMES):
            path = commanded.path(index) * 1000
            traces.append(_commanded_trace(name, path[:, 1], path[:, 0], traces))
    layout = _layout(plots.steps_title(gait, scale), 320, legend=True)
    # The legs are named on the body, so the legend is one row, in a margin of its own: the
    # plot keeps its size whether or not a command is drawn.
    layout["margin"]["b"] = 70
    layout["legend"] |= {"y": 0, "yref": "container", "yanchor": "bottom"}
    layout["annotations"] = _leg_names(robot)
    across, ahead = steps_axes(robot, arrays, limits)
    # Fixed ranges, the same for every command; y left is reversed (left drawn to the left).
    # Equal scale then shrinks the plot rather than change a range.
    layout["xaxis"] = _AXIS | {
        "range": across[::-1],
        "autorange": False,
        "constrain": "domain",
        "title": {"text": "y left (mm)"},
    }
    layout["yaxis"] = _AXIS | {
        "range": ahead,
        "autorange": False,
        "constrain": "domain",
        "scaleanchor": "x",
        "scaleratio": 1,
        "title": {"text": "x forward (mm)"},
    }
    return go.Figure(traces, layout)


def steps_axes(
    robot: Robot, arrays: GaitArrays, limits: StepLimits
) -> tuple[list[float], list[float]]:
    """The step figure's fixed axes, mm: y left and x forward.

    From the body and the gait's step limits in every direction, not from the command drawn:
    every stroke the engine may take lies within them, so they hold still while driving.
    """
    points = np.concatenate((plots.body_outline(robot), *plots.step_outlines(arrays, limits)))
    ahead = _padded(points[:, 0].min(), points[:, 0].max(), 0.05)
    across = _padded(points[:, 1].min(), points[:, 1].max(), 0.05)
    return across, ahead


def _leg_names(robot: Robot) -> list[dict[str, Any]]:
    """Each leg's name on the body's quarter next to its step region (the legend then needs
    one row only, which leaves the plot the height)."""
    length, width = (size * 250 for size in robot.body.size[:2])  # a quarter, mm
    return [
        {
            "text": plots.LEG_LABELS[name].replace(" ", "<br>"),
            "x": width if name.endswith("l") else -width,
            "y": length * 1.5 if name.startswith("f") else -length * 1.5,
            "showarrow": False,
            "font": {"size": FONT_SIZE - 1, "color": plots.LEG_COLOURS[name]},
        }
        for name in LEG_NAMES
    ]


def _reach_traces(robot: Robot, arrays: GaitArrays, limits: StepLimits) -> list[go.Scatter]:
    """Fig. 7's fixed part: the body, each leg's landing-point reach and the stroke centres."""
    body = plots.body_outline(robot)
    traces = [
        go.Scatter(
            x=body[:, 1],
            y=body[:, 0],
            mode="lines",
            fill="toself",
            fillcolor=plots.BODY_COLOUR,
            line={"color": "grey", "width": 1},
            name="body",
            hoverinfo="skip",
            showlegend=False,
        )
    ]
    for name, outline in zip(LEG_NAMES, plots.step_outlines(arrays, limits), strict=True):
        traces.append(
            go.Scatter(
                x=outline[:, 1],
                y=outline[:, 0],
                mode="lines",
                line={"color": plots.LEG_COLOURS[name]},
                name=plots.LEG_LABELS[name],
                showlegend=False,  # named on the body
            )
        )
    centres = arrays.centres[0] * 1000
    traces.append(
        go.Scatter(
            x=centres[:, 1],
            y=centres[:, 0],
            mode="markers",
            marker={"symbol": "cross-thin", "size": 9, "line": {"color": "black", "width": 1.5}},
            name="stroke centres",
            showlegend=False,
        )
    )
    return traces


def _commanded_trace(
    leg: str, x: np.ndarray, y: np.ndarray, traces: list, axes: dict | None = None
) -> go.Scatter:
    """One leg's commanded paw path, dashed in its colour; the legend names the first only.

    `meta` holds the leg's name.
    """
    first = not any(trace.name == plots.COMMANDED_LABEL for trace in traces)
    return go.Scatter(
        x=x,
        y=y,
        mode="lines",
        line={"color": plots.LEG_COLOURS[leg], "dash": "dash", "width": 1.5},
        name=plots.COMMANDED_LABEL,
        legendgroup="commanded",
        showlegend=first,
        meta=leg,
        **(axes or {}),
    )


_AXIS = {"gridcolor": "#EBF0F8", "zerolinecolor": "#EBF0F8", "linecolor": "#C8D4E3", "ticks": ""}


def _layout(
    title: str, height: int, left: int = 40, top: int = 40, legend: bool = False
) -> dict[str, Any]:
    """The studio panel's look: small margins and font, white, legend in a row below.

    The look is spelled out rather than taken from plotly's "plotly_white" template: assigning
    a template validates all of it, some 20 ms a figure, which the studio pays at every change.
    """
    return {
        "template": {},
        # Clear: viser draws a figure 1.5 px wider than its frame, over the frame's right edge.
        "paper_bgcolor": "rgba(0, 0, 0, 0)",
        "plot_bgcolor": "white",
        "title": {"text": title, "font": {"size": FONT_SIZE + 1}, "x": 0.02},
        "height": height,
        "margin": {"l": left, "r": 10, "t": top, "b": 70 if legend else 40},
        "font": {"size": FONT_SIZE},
        "showlegend": legend,
        "legend": {"orientation": "h", "x": 0, "y": -0.25, "yanchor": "top"},
    }
