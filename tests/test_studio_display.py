"""What the studio shows, without a browser: the floor under the robot, the figures' axes."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import plots, robots
from quadgait.feasibility import step_limits
from quadgait.gait_arrays import GaitArrays
from quadgait.studio import figures
from quadgait.studio.scene import Floor


class _Scene:
    """Stands in for viser's scene: keeps the grid's settings and position."""

    def add_grid(self, name: str, **settings) -> SimpleNamespace:
        self.grid = SimpleNamespace(name=name, **settings)
        return self.grid


def _floor() -> tuple[Floor, SimpleNamespace]:
    scene = _Scene()
    return Floor(SimpleNamespace(scene=scene)), scene.grid


@pytest.mark.parametrize("heading", [0.0, 0.7, 2.5])
def test_the_floor_stays_under_a_robot_walking_far_away(heading) -> None:
    floor, grid = _floor()
    direction = np.array([np.cos(heading), np.sin(heading)])
    moves = 0
    for step in range(2001):  # 10 m in 5 mm steps: 100 s at 0.1 m/s
        body = step * 0.005 * direction
        before = grid.position
        floor.follow(np.array([*body, 0.1]))
        moves += grid.position != before
        centre = np.array(grid.position[:2])
        # The body is never farther from the grid's centre than half a section each way...
        assert np.all(np.abs(body - centre) <= Floor.SECTION / 2 + 1e-9)
        # ...so the floor reaches out at least 1.8 m all round it.
        assert np.all(np.abs(body - centre) + 1.8 <= Floor.SIZE / 2)
        # Moved by whole sections: every line lies where a line lay.
        np.testing.assert_allclose(np.round(centre / Floor.SECTION) * Floor.SECTION, centre)
        assert grid.position[2] == 0.0
    assert moves <= 2 * 10.0 / Floor.SECTION + 2  # once a section crossed, not every frame


def test_a_floor_under_a_standing_robot_does_not_move() -> None:
    floor, grid = _floor()
    first = grid.position
    for wobble in np.linspace(-0.1, 0.1, 50):
        floor.follow(np.array([wobble, -wobble, 0.1]))
    assert grid.position == first == (0.0, 0.0, 0.0)
    assert (grid.width, grid.height, grid.cell_size) == (Floor.SIZE, Floor.SIZE, Floor.CELL)
    sections = Floor.SECTION / Floor.CELL  # a section is whole cells
    assert abs(sections - round(sections)) < 1e-9


# --- the figures' axes -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def ers210():
    return robots.load("ers210")


@pytest.fixture(scope="module", params=["trot", "pace", "ers210-trot"])
def walking(request, ers210):
    """A gait, its arrays and its step limits in every direction, as the studio draws them."""
    gait = gait_module.preset(request.param)
    arrays = GaitArrays.of(ers210, [gait])
    return gait, arrays, step_limits(ers210, arrays, directions=72)


COMMANDS = [(0.0, 0.0, 0.0), (0.05, 0.0, 0.0), (0.4, 0.0, 0.0), (-0.2, 0.1, 0.0), (0.0, 0.0, 1.5)]


def _axis_ranges(figure) -> dict[str, tuple[float, float]]:
    layout = figure.to_plotly_json()["layout"]
    return {name: tuple(axis["range"]) for name, axis in layout.items() if "axis" in name}


def test_the_step_figure_keeps_its_axes_for_every_command(ers210, walking) -> None:
    gait, _, limits = walking
    drawn = []
    for command in COMMANDS:
        command = np.array(command)
        commanded = plots.commanded_stroke(ers210, gait, command) if np.any(command) else None
        figure = figures.steps(gait, ers210, limits, command, commanded)
        ranges = _axis_ranges(figure)
        assert ranges["xaxis"][0] > ranges["xaxis"][1]  # y left is drawn to the left
        assert figure.layout.xaxis.autorange is False and figure.layout.yaxis.autorange is False
        drawn.append(ranges)
        # Everything drawn lies within the axes: body, reach, strokes, commanded paths.
        (low_y, high_y), (low_x, high_x) = sorted(ranges["xaxis"]), ranges["yaxis"]
        for trace in figure.data:
            assert np.all((low_y <= np.array(trace.x)) & (np.array(trace.x) <= high_y)), trace.name
            assert np.all((low_x <= np.array(trace.y)) & (np.array(trace.y) <= high_x)), trace.name
    assert all(ranges == drawn[0] for ranges in drawn)


def test_the_stroke_figure_keeps_its_axes_for_every_command(ers210, walking) -> None:
    gait, arrays, limits = walking
    drawn = []
    for command in COMMANDS[1:]:
        vectors = plots.shown_vectors(ers210, arrays, np.array(command), limits)
        commanded = plots.commanded_stroke(ers210, gait, np.array(command))
        figure = figures.stroke(gait, ers210, vectors, limits=limits, commanded=commanded)
        drawn.append(_axis_ranges(figure))
        for trace in figure.data:
            x_range = drawn[-1]["xaxis" if trace.xaxis == "x" else "xaxis2"]
            assert np.all((x_range[0] <= np.array(trace.x)) & (np.array(trace.x) <= x_range[1]))
            z_range = drawn[-1]["yaxis"]
            assert np.all((z_range[0] <= np.array(trace.y)) & (np.array(trace.y) <= z_range[1]))
    example = figures.stroke(gait, ers210, limits=limits)
    assert all(ranges == drawn[0] == _axis_ranges(example) for ranges in drawn)


def test_the_stroke_figure_says_when_its_stroke_is_only_an_example(ers210, walking) -> None:
    gait, arrays, limits = walking
    standing = figures.stroke(gait, ers210, limits=limits).layout.title.text
    assert figures.EXAMPLE_STROKE in standing and "stands" in standing
    vectors = plots.shown_vectors(ers210, arrays, np.array([0.1, 0.0, 0.0]), limits)
    walking_title = figures.stroke(gait, ers210, vectors, limits=limits).layout.title.text
    assert figures.EXAMPLE_STROKE not in walking_title


class _Lines:
    """Stands in for viser's scene: keeps each line set as it is drawn."""

    def __init__(self) -> None:
        self.lines: dict[str, SimpleNamespace] = {}

    def add_line_segments(self, name: str, **settings) -> SimpleNamespace:
        self.lines[name] = SimpleNamespace(**settings, remove=lambda: self.lines.pop(name))
        return self.lines[name]


def test_the_body_path_and_the_odometry_path_are_drawn_side_by_side_with_their_gap() -> None:
    from quadgait.studio.app import odometry_text
    from quadgait.studio.scene import OdometryPaths

    scene = _Lines()
    paths = OdometryPaths(SimpleNamespace(scene=scene))
    assert paths.error() is None
    for k in range(101):  # the body walks 0.5 m along x; the odometry believes 0.55 m
        paths.add(np.array([0.005 * k, 0.0, 0.1, 1, 0, 0, 0]), np.array([0.0055 * k, 0.0, 0.0]))
    paths.draw()
    body, odometry = scene.lines["/paths/body-1"].points, scene.lines["/paths/odometry-1"].points
    assert body.shape == odometry.shape == (100, 2, 3)  # one segment between each two poses
    assert body[-1, 1, 0] == pytest.approx(0.5) and odometry[-1, 1, 0] == pytest.approx(0.55)
    assert paths.error() == pytest.approx(0.05)
    text = odometry_text({"walked": 0.5, "calibrated": False}, paths.error())
    assert text == (
        "odometry (uncalibrated: the command alone) 50 mm from the body after 0.50 m walked "
        "(10.0% of it)"
    )
    assert "calibrated) 50 mm" in odometry_text({"walked": 0.5, "calibrated": True}, 0.05)
    assert odometry_text({"walked": None}, 0.05) == ""  # a robot that does not know its pose
    paths.clear()
    assert paths.error() is None


def test_a_long_path_is_drawn_in_pieces_and_a_redraw_sends_only_the_newest() -> None:
    from quadgait.studio.scene import OdometryPaths

    scene = _Lines()
    paths = OdometryPaths(SimpleNamespace(scene=scene))
    piece, kept = OdometryPaths.PIECE, OdometryPaths.POINTS
    walked = kept + 3 * piece  # more than is kept
    for k in range(walked):
        paths.add(np.array([0.001 * k, 0.0, 0.1, 1, 0, 0, 0]), np.array([0.001 * k, 0.0, 0.0]))
        if k % 30 == 0:  # once a second
            sent = {name: line.points for name, line in scene.lines.items()}
            paths.draw()
            changed = [
                name for name, line in scene.lines.items() if line.points is not sent.get(name)
            ]
            assert len(changed) <= 4  # the newest piece of each path (and a new one begun)
            assert all(len(scene.lines[name].points) <= piece + 1 for name in changed)
    paths.draw()
    body = sorted(
        (line for name, line in scene.lines.items() if name.startswith("/paths/body")),
        key=lambda line: line.points[0, 0, 0],
    )
    segments = np.concatenate([line.points for line in body])
    assert kept - piece <= len(segments) <= kept + piece  # about as much as is kept
    # One unbroken path: each piece starts where the one before ends, up to the newest point.
    for before, after in itertools.pairwise(body):
        np.testing.assert_array_equal(before.points[-1, 1], after.points[0, 0])
    assert segments[-1, 1, 0] == pytest.approx(0.001 * (walked - 1))
    paths.clear()
    assert len([name for name in scene.lines if name.startswith("/paths/body")]) == 1


class _Segments:
    """Stands in for viser's scene: counts what each line set is sent."""

    def __init__(self) -> None:
        self.sent: dict[str, int] = {}

    def add_line_segments(self, name: str, **settings):
        sent = self.sent

        class Line(SimpleNamespace):
            def __setattr__(self, field: str, value) -> None:
                if field == "points":
                    sent[name] = sent.get(name, 0) + 1
                super().__setattr__(field, value)

        return Line(remove=lambda: None, **settings)


def test_a_robot_standing_still_sends_its_page_no_traces_or_paths_to_draw_again() -> None:
    # A page draws its 3D view anew for every scene message: a standing robot's paws tremble
    # by micrometres, and sending that kept a software-rendered page drawing all the time.
    from quadgait.studio.scene import OdometryPaths, PawTraces

    scene = _Segments()
    server = SimpleNamespace(scene=scene)
    traces, paths = PawTraces(server, 30.0), OdometryPaths(server)
    rng = np.random.default_rng(0)
    paws = np.array([[0.06, 0.07, 0], [0.06, -0.07, 0], [-0.06, 0.07, 0], [-0.06, -0.07, 0]])
    torso = np.array([0.0, 0.0, 0.1, 1, 0, 0, 0])

    def stand(frames: int) -> None:
        for _ in range(frames):
            traces.add(paws + rng.normal(0.0, 5e-6, paws.shape))  # 5 µm: unseen
            paths.add(torso + np.r_[rng.normal(0.0, 5e-6, 3), 0, 0, 0, 0], np.zeros(3))
            traces.draw()
            paths.draw()

    stand(200)  # longer than a trace: it holds the standing paws only
    before = dict(scene.sent)
    stand(100)
    assert scene.sent == before, "nothing new to see, nothing sent"
    paws[0, 0] += 0.002  # one paw steps 2 mm
    torso[0] += 0.002
    stand(1)
    assert scene.sent["/traces"] == before["/traces"] + 1
    body, odometry = "/paths/body-1", "/paths/odometry-1"
    assert scene.sent.get(body, 0) == before.get(body, 0) + 1
    assert scene.sent.get(odometry, 0) == before.get(odometry, 0)  # it did not move


def test_the_timing_figure_is_sent_only_when_its_clock_moved() -> None:
    from quadgait.studio.figure_panel import FigurePanel, TimingMark

    plot = SimpleNamespace(_plotly_json_str="")
    mark = TimingMark(figures.timing(gait_module.preset("trot")))
    panel = SimpleNamespace(_phase=0.0, _mark=mark, timing_plot=plot)
    FigurePanel.mark_phase(panel, 0.25)
    sent = plot._plotly_json_str
    assert '"x0": 0.25' in sent
    plot._plotly_json_str = "kept"
    FigurePanel.mark_phase(panel, 0.25)  # the clock where it was
    assert plot._plotly_json_str == "kept"
    FigurePanel.mark_phase(panel, 0.5)
    assert '"x0": 0.5' in plot._plotly_json_str


class _Lights:
    """A viser scene that records how it was asked to light the view."""

    def __init__(self) -> None:
        self.asked: list[tuple] = []

    def configure_default_lights(self, enabled: bool = True, cast_shadow: bool = True) -> None:
        self.asked.append(("default lights", enabled, cast_shadow))

    def configure_environment_map(self, hdri) -> None:
        self.asked.append(("environment map", hdri))

    def add_light_hemisphere(self, name: str, **_):
        self.asked.append(("sky light", name))
        return SimpleNamespace(remove=lambda: self.asked.append(("removed", name)))


def test_plain_light_has_no_shadows_or_environment_map_and_full_light_has_them_back() -> None:
    from quadgait.studio.scene import Lighting

    full, plain = _Lights(), _Lights()
    Lighting(SimpleNamespace(scene=full), "full")
    assert full.asked == [], "full: the page's own lights, shadows and environment map"
    lighting = Lighting(SimpleNamespace(scene=plain), "plain")
    assert plain.asked == [
        ("default lights", True, False),
        ("environment map", None),
        ("sky light", "/sky"),  # a light the robot is seen by, in its colours
    ]
    plain.asked.clear()
    lighting.set("plain")
    assert plain.asked == [], "already so: nothing sent"
    lighting.set("full")  # the View tab's light, chosen back
    assert plain.asked == [
        ("default lights", True, True),
        ("environment map", "city"),  # viser's page lights with it before it is told otherwise
        ("removed", "/sky"),
    ]
    assert lighting.kind == "full"
    with pytest.raises(ValueError, match="light: one of full, plain; got 'dim'"):
        lighting.set("dim")
    assert lighting.kind == "full"


def test_the_command_lines_light_choices_are_the_scenes() -> None:
    import argparse

    from quadgait.cli.options import page_options
    from quadgait.studio.scene import LIGHTS

    parser = argparse.ArgumentParser()
    page_options(parser)
    (light,) = [action for action in parser._actions if action.dest == "light"]
    assert tuple(light.choices) == LIGHTS and light.default == "full"


def test_the_timing_mark_stays_while_the_legs_rest() -> None:
    # At a zero command the gait clock runs on but no paw lifts: a mark moving through the
    # timing figure would say the legs step.
    from quadgait.studio.app import Studio

    marked: list[float] = []
    studio = SimpleNamespace(
        live=SimpleNamespace(add=lambda message: None),
        _drafting=lambda: False,
        preview=SimpleNamespace(on=False),
        _due=lambda name, now: name == "timing",
        figures=SimpleNamespace(mark_phase=marked.append),
        replay=None,
    )
    for phase, resting in ((0.1, 0.0), (0.2, 0.5), (0.3, 1.0), (0.4, 1.0), (0.5, None)):
        Studio._on_telemetry(studio, {"frame": 1, "phase": phase, "resting": resting})
    assert marked == [0.1, 0.2, 0.5]  # not while standing; a robot that does not say: as ever


def test_the_status_says_standing_while_the_legs_rest() -> None:
    # At a zero command the walk is in charge but every paw is down: "walking" misled.
    from quadgait.studio.app import Studio

    def status(resting) -> str:
        studio = SimpleNamespace(
            replay=None,
            robot=SimpleNamespace(title="Sony AIBO ERS-210"),
            session=SimpleNamespace(
                state={"frame": 9, "resting": resting}, address=("127.0.0.1", 7710),
                connected=True, fallen=False, modified=False, driven=True,
                gait=SimpleNamespace(name="ers210-trot"), current_refusal=lambda: None,
            ),
            _drafting=lambda: False,
            preview=SimpleNamespace(on=False),
            scene=SimpleNamespace(paths=SimpleNamespace(error=lambda: None)),
            status=SimpleNamespace(content=""),
            message=SimpleNamespace(content=""),
            panel=SimpleNamespace(editing=lambda: False),
        )  # fmt: skip
        Studio._show_status(studio)
        return studio.status.content.splitlines()[0].rstrip()

    assert status(1.0).endswith("· standing, ready to walk")
    assert status(0.4).endswith("· walking")  # stepping, or settling into a stand
    assert status(None).endswith("· walking")  # a robot or recording that does not say
