"""The paper's figures: the shared data in `plots`, its matplotlib drawing, and the studio's
plotly drawing of the same data."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import plots, robots
from quadgait.command import Command
from quadgait.engine import Engine
from quadgait.feasibility import StepLimits, largest_command, step_limits
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import LEG_NAMES
from quadgait.studio import figures
from quadgait.walk import stroke_vectors


@pytest.fixture(scope="module")
def robot() -> robots.Robot:
    return robots.load("ers210")


@pytest.fixture(scope="module")
def trot() -> gait_module.Gait:
    return gait_module.preset("trot")


@pytest.fixture(scope="module")
def arrays(robot, trot) -> GaitArrays:
    return GaitArrays.of(robot, [trot])


@pytest.fixture(scope="module")
def limits(robot, arrays) -> StepLimits:
    return step_limits(robot, arrays)


def _trace(figure, name: str):
    (trace,) = [trace for trace in figure.data if trace.name == name]
    return trace


# --- Fig. 3, timing ----------------------------------------------------------------------------


def test_timing_figure_is_raised_exactly_while_each_paw_is_in_the_air() -> None:
    pace = gait_module.preset("pace")
    figure = figures.timing(pace)
    times = np.arange(figures.TIMING_PERIODS * figures.TIMING_SAMPLES) / figures.TIMING_SAMPLES
    for row, name in enumerate(LEG_NAMES):
        trace = _trace(figure, plots.LEG_LABELS[name])
        x, y = np.asarray(trace.x), np.asarray(trace.y)
        assert trace.line.shape == "hv"  # each value holds until the next point
        held = y[np.searchsorted(x, times, side="right") - 1]
        raised = held - (3 - row)
        expected = gait_module.in_air(times + pace.leg_phase_offsets[row], pace.power_ratio)
        np.testing.assert_array_equal(raised > 0, expected)
        assert set(np.round(raised, 12)) == {0.0, figures.RAISE}
        assert x[0] == 0 and x[-1] == figures.TIMING_PERIODS


def test_pace_moves_the_legs_of_one_side_together() -> None:
    figure = figures.timing(gait_module.preset("pace"))
    for left, right in (("fl", "rl"), ("fr", "rr")):
        first, second = (_trace(figure, plots.LEG_LABELS[name]) for name in (left, right))
        np.testing.assert_array_equal(first.x, second.x)
        np.testing.assert_allclose(np.asarray(first.y) - np.asarray(second.y), 2.0)


def test_timing_marker_sits_at_the_clock_phase_in_each_period(trot) -> None:
    figure = figures.timing(trot, phase=0.3)
    assert [shape.x0 for shape in figure.layout.shapes] == pytest.approx([0.3, 1.3])
    assert [shape.x1 for shape in figure.layout.shapes] == pytest.approx([0.3, 1.3])
    figures.mark_phase(figure, 2.7)  # the clock counts periods; the marker shows its phase
    assert [shape.x0 for shape in figure.layout.shapes] == pytest.approx([0.7, 1.7])
    assert figures.timing(trot).layout.shapes == ()
    assert figures.mark_phase(figure, None).layout.shapes == ()


def test_timing_title_names_the_gaits_parameters(trot) -> None:
    title = figures.timing(trot).layout.title.text
    for value in (trot.power_ratio, trot.left_right_phase, trot.diagonal_phase, trot.period):
        assert f"{value:g}" in title
    assert {"β", "α", "φ", trot.name} <= set(title.replace(":", " ").split())


def test_timing_title_rounds_a_tuned_gaits_values_to_three_figures() -> None:
    tuned = gait_module.preset("ers210-trot")  # period 0.18029 s, β 0.59864
    title = figures.timing(tuned).layout.title.text
    assert "period 0.18 s" in title and "β = 0.599" in title
    assert "0.18029" not in title


# --- Fig. 2, stroke ----------------------------------------------------------------------------


def test_stroke_paths_start_at_touchdown_and_run_along_the_floor_in_stance(robot, trot) -> None:
    vectors = np.tile([0.02, 0.005], (4, 1))
    paths = plots.stroke_paths(trot, robot, vectors)
    assert list(paths) == list(LEG_NAMES)
    for name, path in paths.items():
        np.testing.assert_allclose(path.path[0], path.landing)
        assert path.landing[2] == pytest.approx(path.leaving[2])  # both on the floor
        np.testing.assert_allclose((path.landing - path.leaving)[:2], vectors[0] * 1000)
        # x is measured from the leg's own shoulder.
        centre = (path.landing + path.leaving) / 2
        expected = (trot.front_foot if name in plots.FRONT_LEGS else trot.back_foot)[0] * 1000
        assert centre[0] == pytest.approx(expected, abs=1e-9)
        assert path.path[:, 2].max() > path.landing[2]  # the swing lifts the paw


def test_stroke_figure_shows_the_stroke_paths_with_the_rear_legs_in_the_right_panel(
    robot, trot, limits
) -> None:
    vectors = np.tile([0.02, 0.0], (4, 1))
    figure = figures.stroke(trot, robot, vectors, limits=limits)
    paths = plots.stroke_paths(trot, robot, vectors)
    for name, path in paths.items():
        label = plots.LEG_LABELS[name]
        line, ends = _trace(figure, label), _trace(figure, f"{label}: landing, leaving")
        panel = "x" if name in plots.FRONT_LEGS else "x2"
        assert line.xaxis == ends.xaxis == panel
        np.testing.assert_allclose(line.x, path.path[:, 0])
        np.testing.assert_allclose(line.y, path.path[:, 2])
        np.testing.assert_allclose(ends.x, [path.landing[0], path.leaving[0]])
        np.testing.assert_allclose(ends.y, [path.landing[2], path.leaving[2]])
        assert ends.marker.symbol == ("triangle-down", "triangle-up")
    layout = figure.layout
    assert (layout.xaxis.scaleanchor, layout.xaxis2.scaleanchor) == ("y", "y2")
    assert layout.yaxis2.matches == "y"
    assert [note.text for note in layout.annotations] == ["front legs", "rear legs"]


def test_stroke_figure_by_default_steps_half_the_forward_step_limit(robot, trot, limits) -> None:
    figure = figures.stroke(trot, robot, limits=limits)
    for index, name in enumerate(LEG_NAMES):
        ends = _trace(figure, f"{plots.LEG_LABELS[name]}: landing, leaving")
        length = ends.x[0] - ends.x[1]
        assert length == pytest.approx(0.5 * limits.length[0, index, 0] * 1000)


# --- Fig. 7, steps -----------------------------------------------------------------------------


def test_step_outlines_are_closed_and_reach_half_the_limit_from_the_stroke_centre(
    arrays, limits
) -> None:
    outlines = plots.step_outlines(arrays, limits)
    assert outlines.shape == (4, len(limits.directions) + 1, 2)
    np.testing.assert_allclose(outlines[:, 0], outlines[:, -1])
    reach = np.linalg.norm(outlines[:, :-1] - arrays.centres[0][:, None] * 1000, axis=-1)
    np.testing.assert_allclose(reach, 0.5 * limits.length[0] * 1000, atol=1e-9)


def test_steps_figure_draws_the_step_outlines_seen_from_above(robot, trot, arrays, limits) -> None:
    figure = figures.steps(trot, robot, limits)
    for name, outline in zip(LEG_NAMES, plots.step_outlines(arrays, limits), strict=True):
        trace = _trace(figure, plots.LEG_LABELS[name])
        np.testing.assert_allclose(trace.x, outline[:, 1])  # y left across
        np.testing.assert_allclose(trace.y, outline[:, 0])  # x forward up
    centres = _trace(figure, "stroke centres")
    np.testing.assert_allclose(centres.x, arrays.centres[0, :, 1] * 1000)
    np.testing.assert_allclose(_trace(figure, "body").y, plots.body_outline(robot)[:, 0])
    low, high = figure.layout.xaxis.range
    assert low > high  # reversed: left is drawn to the left
    assert figure.layout.yaxis.scaleanchor == "x"
    assert not [trace for trace in figure.data if trace.name == "command strokes"]
    assert "scaled" not in figure.layout.title.text


@pytest.mark.parametrize("vx", [0.01, 1.0])
def test_command_strokes_are_the_command_scaled_within_the_step_limits(
    robot, trot, arrays, limits, vx
) -> None:
    command = np.array([vx, 0.2 * vx, 1.0 * vx])
    figure = figures.steps(trot, robot, limits, command)
    raw = stroke_vectors(command[None], arrays.centres, arrays.stance_time)
    engine = Engine(robot, trot)  # the figure scales a command as the motion engine does
    engine.step(Command(*command))
    scale = engine.scale
    assert scale <= limits.scale(raw)[0]
    assert (scale == 1.0) == (vx == 0.01)  # a small command fits; a large one is scaled down
    segments = [trace for trace in figure.data if trace.name == "command strokes"]
    assert len(segments) == 4
    for index, trace in enumerate(segments):
        start = np.array([trace.y[0], trace.x[0]])  # back to (x forward, y left)
        end = np.array([trace.y[1], trace.x[1]])
        np.testing.assert_allclose(end - start, raw[0, index] * scale * 1000)
        np.testing.assert_allclose((start + end) / 2, arrays.centres[0, index] * 1000)
    assert f"×{scale:.2f}" in figure.layout.title.text


def test_every_figure_serialises_to_json(robot, trot, limits) -> None:
    for figure in (
        figures.timing(trot, 0.25),
        figures.stroke(trot, robot, limits=limits),
        figures.steps(trot, robot, limits),
        figures.steps(trot, robot, limits, np.array([0.1, 0.0, 0.5])),
    ):
        text = figure.to_json()
        assert "NaN" not in text
        data = json.loads(text)
        assert data["layout"]["plot_bgcolor"] == "white"
        assert data["layout"]["height"] <= 320


# --- The matplotlib figures draw the same data ---------------------------------------------------


def _leg_lines(axes) -> dict[str, np.ndarray]:
    labels = {label: name for name, label in plots.LEG_LABELS.items()}
    return {
        labels[line.get_label()]: line.get_xydata()
        for line in axes.get_lines()
        if line.get_label() in labels
    }


def test_matplotlib_stroke_figure_draws_the_stroke_paths(robot, trot) -> None:
    command = Command(0.05)
    figure = plots.stroke(trot, robot, command)
    front, rear = figure.axes
    arrays = GaitArrays.of(robot, [trot])
    paths = plots.stroke_paths(trot, robot, plots.shown_vectors(robot, arrays, command.as_array()))
    drawn = {**_leg_lines(front), **_leg_lines(rear)}
    assert set(_leg_lines(front)) == {"fl", "fr"} and set(_leg_lines(rear)) == {"rl", "rr"}
    for name, path in paths.items():
        np.testing.assert_allclose(drawn[name], path.path[:, [0, 2]])


def test_matplotlib_steps_figure_draws_the_step_outlines(robot, trot, arrays) -> None:
    figure = plots.steps(trot, robot, Command(0.05, 0.0, 0.3))
    (axes,) = figure.axes
    outlines = plots.step_outlines(arrays, step_limits(robot, arrays, directions=72))
    drawn = _leg_lines(axes)
    assert list(drawn) == list(LEG_NAMES)
    for name, outline in zip(LEG_NAMES, outlines, strict=True):
        np.testing.assert_allclose(drawn[name], outline[:, ::-1])
    assert len(axes.texts) == 4  # one arrow per leg
    assert "scaled" in axes.get_title()


def test_matplotlib_timing_figure_spans_two_periods_with_the_marker(trot) -> None:
    figure = plots.timing(trot, marker=0.4)
    (axes,) = figure.axes
    assert axes.get_xlim() == (0, 2)
    markers = [line.get_xdata()[0] for line in axes.get_lines() if line.get_color() == "orange"]
    assert markers == pytest.approx([0.4, 1.4])


# --- The path the engine really commands ---------------------------------------------------------


@pytest.fixture(scope="module")
def reach_gait() -> gait_module.Gait:
    """A gait whose steps only reach and the joint ranges bound: at speed the engine's servo
    rate limit, not the design, shapes its path."""
    return gait_module.preset("ers210-trot").replace(
        step_limit="reach", stroke="trapezoid", step_fraction=0.5, front_lift=0.01, back_lift=0.01
    )


def _largest_forward(robot, gait) -> np.ndarray:
    arrays = GaitArrays.of(robot, [gait])
    return largest_command(arrays, step_limits(robot, arrays), "forward")[0]


def _commanded_traces(figure) -> dict[str, object]:
    return {trace.meta: trace for trace in figure.data if trace.name == plots.COMMANDED_LABEL}


def test_at_a_small_command_the_commanded_path_is_the_designed_one(robot, trot) -> None:
    command = Command(0.03, 0.0, 0.1)
    commanded = plots.commanded_stroke(robot, trot, command)
    frames = round(trot.period / robot.motion_frame)
    assert commanded.paws.shape == commanded.designed.shape == (4, frames, 3)
    assert commanded.targets.shape == (frames, 12)
    # Forward kinematics of the targets, back in the level frame, give the designed paws.
    assert commanded.departure.max() < 1e-3
    np.testing.assert_allclose(commanded.lift, [trot.front_lift] * 2 + [trot.back_lift] * 2)
    np.testing.assert_array_equal(commanded.stance, commanded.phases < trot.power_ratio)
    # The figures draw no second path where there is nothing to see.
    limits = step_limits(robot, GaitArrays.of(robot, [trot]))
    assert not _commanded_traces(figures.stroke(trot, robot, limits=limits, commanded=commanded))
    drawn = plots.stroke(trot, robot, command)
    assert not [line for axes in drawn.axes for line in axes.get_lines() if line.get_gid()]


def test_a_reach_gait_at_its_largest_command_departs_within_the_speed_limits(
    robot, reach_gait
) -> None:
    command = _largest_forward(robot, reach_gait)
    commanded = plots.commanded_stroke(robot, reach_gait, command)
    assert commanded.departure.min() > 0.005  # the rate limit cuts every leg's corners
    assert commanded.stance_departure.max() > 0.005
    # ...because the targets never change faster than the joints' speed limits allow.
    step = robot.joint_array("max_speed").reshape(12) * robot.motion_frame
    assert np.all(np.abs(np.diff(commanded.targets, axis=0)) <= step * (1 + 1e-9))
    lower, upper = (robot.joint_array(bound).reshape(12) for bound in ("lower", "upper"))
    assert np.all((commanded.targets >= lower) & (commanded.targets <= upper))


def test_stroke_figures_draw_the_commanded_path_beside_the_designed_one(robot, reach_gait) -> None:
    command = _largest_forward(robot, reach_gait)
    commanded = plots.commanded_stroke(robot, reach_gait, command)
    arrays = GaitArrays.of(robot, [reach_gait])
    origins = plots.shoulder_origins(robot, arrays)
    limits = step_limits(robot, arrays)
    vectors = plots.shown_vectors(robot, arrays, command, limits)
    traces = _commanded_traces(
        figures.stroke(reach_gait, robot, vectors, limits=limits, commanded=commanded)
    )
    assert list(traces) == list(LEG_NAMES)
    assert [trace.showlegend for trace in traces.values()] == [True, False, False, False]
    for index, (name, trace) in enumerate(traces.items()):
        path = (commanded.path(index) - origins[index]) * 1000
        np.testing.assert_allclose(trace.x, path[:, 0])
        np.testing.assert_allclose(trace.y, path[:, 2])
        assert trace.line.dash == "dash"
        assert trace.xaxis == ("x" if name in plots.FRONT_LEGS else "x2")
    drawn = plots.stroke(reach_gait, robot, Command(*command))
    lines = {line.get_gid(): line for axes in drawn.axes for line in axes.get_lines()}
    for index, name in enumerate(LEG_NAMES):
        line = lines[f"commanded {name}"]
        path = (commanded.path(index) - origins[index]) * 1000
        np.testing.assert_allclose(line.get_xydata(), path[:, [0, 2]])
        assert line.get_linestyle() == "--"
    legends = [text.get_text() for axes in drawn.axes for text in axes.get_legend().get_texts()]
    assert legends.count(plots.COMMANDED_LABEL) == 2  # once in each panel
    # Equal scale on shared z, and the whole stroke in view.
    drawn.draw_without_rendering()
    for axes in drawn.axes:
        assert axes.get_aspect() == 1.0
        low, high = axes.get_xlim()
        for line in axes.get_lines():
            assert low <= line.get_xdata().min() and line.get_xdata().max() <= high


def test_step_figures_draw_the_commanded_paw_paths_from_above(robot, reach_gait) -> None:
    command = _largest_forward(robot, reach_gait)
    commanded = plots.commanded_stroke(robot, reach_gait, command)
    arrays = GaitArrays.of(robot, [reach_gait])
    limits = step_limits(robot, arrays, directions=72)
    figure = figures.steps(reach_gait, robot, limits, command, commanded)
    assert "NaN" not in figure.to_json()
    traces = _commanded_traces(figure)
    assert list(traces) == list(LEG_NAMES)
    drawn = plots.steps(reach_gait, robot, Command(*command))
    (axes,) = drawn.axes
    lines = {line.get_gid(): line for line in axes.get_lines()}
    for index, name in enumerate(LEG_NAMES):
        path = commanded.path(index) * 1000
        np.testing.assert_allclose(traces[name].x, path[:, 1])  # y left across
        np.testing.assert_allclose(traces[name].y, path[:, 0])  # x forward up
        np.testing.assert_allclose(lines[f"commanded {name}"].get_xydata(), path[:, 1::-1])
    assert not _commanded_traces(figures.steps(reach_gait, robot, limits, command))
