"""The studio's figures: drawn from the step limits the robot computed, each rebuilt only when
what it shows changed, and the clock mark moved without a rebuild."""

from __future__ import annotations

import contextlib
import json
import tempfile
import time
from types import SimpleNamespace

import numpy as np
import pytest

from quadgait import feasibility, plots, robots
from quadgait import gait as gait_module
from quadgait.feasibility import StepLimits, step_limits
from quadgait.gait_arrays import GaitArrays
from quadgait.robots import LEG_NAMES
from quadgait.studio import figure_panel, figures
from quadgait.studio.figure_panel import FigurePanel, figure_inputs
from quadgait.studio.session import RobotStepLimits, Session


@pytest.fixture(scope="module")
def ers210() -> robots.Robot:
    return robots.load("ers210")


@pytest.fixture(scope="module")
def trot() -> gait_module.Gait:
    return gait_module.resolve(robots.load("ers210").default_gait)


@pytest.fixture(scope="module")
def limits(ers210, trot) -> StepLimits:
    return step_limits(ers210, GaitArrays.of(ers210, [trot]))


class _Gui:
    """Stands in for viser's GUI: each plot keeps the figure (and the JSON) last sent."""

    def add_plotly(self, figure, aspect):
        return SimpleNamespace(figure=figure, _plotly_json_str=figure.to_json())


class _Panel:
    @contextlib.contextmanager
    def add_tab(self, *_):
        yield


class _Shown:
    """What the panel is asked to draw: the robot's gait, the command, its step limits."""

    def __init__(self, gait, limits) -> None:
        self.gait, self.command, self.limits = gait, (0.0, 0.0, 0.0), limits

    def __call__(self):
        return self.gait, self.command, self.limits


def _panel(robot, shown) -> tuple[FigurePanel, list]:
    outlines: list = []
    regions = SimpleNamespace(set_outlines=outlines.append)
    return FigurePanel(_Gui(), _Panel(), robot, regions, shown), outlines


def _rebuilt(panel: FigurePanel, change=lambda: None) -> set[str]:
    """The figures a redraw after `change` rebuilds."""
    before = dict(panel.rebuilds)
    change()
    panel.draw()
    return {name for name, count in panel.rebuilds.items() if count != before.get(name, 0)}


def test_each_figure_is_rebuilt_only_when_what_it_shows_changes(ers210, trot, limits) -> None:
    shown = _Shown(trot, limits)
    panel, outlines = _panel(ers210, shown)
    assert _rebuilt(panel) == {"stroke", "steps", "regions"}  # the timing figure came first
    assert _rebuilt(panel) == set()  # nothing changed
    assert len(outlines) == 1

    def change(**fields):
        return lambda: setattr(shown, "gait", shown.gait.replace(**fields))

    assert _rebuilt(panel, change(description="a note")) == set()
    assert _rebuilt(panel, change(left_right_phase=0.45)) == {"timing"}
    assert _rebuilt(panel, change(front_lift=0.02)) == {"stroke"}
    assert _rebuilt(panel, change(front_height=trot.front_height - 0.005)) == {
        "stroke",
        "steps",
        "regions",
    }
    # New limits with the same numbers (the robot counted a switch): nothing to redraw.
    same = StepLimits(limits.directions.copy(), limits.length.copy())
    assert _rebuilt(panel, lambda: setattr(shown, "limits", same)) == set()
    shorter = StepLimits(limits.directions, 0.9 * limits.length)
    assert _rebuilt(panel, lambda: setattr(shown, "limits", shorter)) == {
        "stroke",
        "steps",
        "regions",
    }
    # While the gait's own limits are on their way, the figures that draw them wait.
    assert _rebuilt(panel, lambda: setattr(shown, "limits", None)) == set()
    assert _rebuilt(panel, change(back_lift=0.02)) == set()
    assert _rebuilt(panel, lambda: setattr(shown, "limits", shorter)) == {"stroke"}
    # A walk command shows the engine's path for it: the stroke and step figures, not the rest.
    assert _rebuilt(panel, lambda: setattr(shown, "command", (0.05, 0.0, 0.0))) == {
        "stroke",
        "steps",
    }
    assert _rebuilt(panel, change(period=trot.period + 0.02)) == {"timing", "stroke", "steps"}
    assert _rebuilt(panel, lambda: setattr(shown, "command", (0.0, 0.0, 0.0))) == {
        "stroke",
        "steps",
    }
    assert _rebuilt(panel, change(period=trot.period)) == {"timing"}  # standing: stroke alike


def test_the_figures_draw_the_limits_they_are_given(ers210, trot, limits) -> None:
    shorter = StepLimits(limits.directions, 0.5 * limits.length)
    panel, outlines = _panel(ers210, _Shown(trot, shorter))
    panel.draw()
    arrays = GaitArrays.of(ers210, [trot])
    expected = plots.step_outlines(arrays, shorter)
    for index, name in enumerate(LEG_NAMES):
        drawn = next(
            trace
            for trace in panel.steps_plot.figure.data
            if trace.name == plots.LEG_LABELS[name] and trace.mode == "lines"
        )
        np.testing.assert_allclose(drawn.x, expected[index, :, 1])
        np.testing.assert_allclose(drawn.y, expected[index, :, 0])
    np.testing.assert_allclose(outlines[-1], expected / 1000.0)


def test_the_clock_mark_moves_without_rebuilding_the_timing_figure(ers210, trot, limits) -> None:
    panel, _ = _panel(ers210, _Shown(trot, limits))
    panel.draw()
    figure, rebuilt = panel.timing_plot.figure, panel.rebuilds["timing"]
    panel.mark_phase(2.3)
    sent = json.loads(panel.timing_plot._plotly_json_str)
    assert [shape["x0"] for shape in sent["layout"]["shapes"]] == pytest.approx([0.3, 1.3])
    assert (
        sent["layout"]["shapes"]
        == json.loads(figures.mark_phase(figures.timing(trot), 2.3).to_json())["layout"]["shapes"]
    )
    assert sent["data"] == json.loads(figures.timing(trot).to_json())["data"]
    assert panel.timing_plot.figure is figure and panel.rebuilds["timing"] == rebuilt


def test_figure_inputs_leave_out_the_limit_figures_without_limits(trot) -> None:
    assert set(figure_inputs(trot, (0.0, 0.0, 0.0), None)) == {"timing"}


# --- the session: the robot's step limits, fetched off the telemetry path ----------------------


def _reply(ers210, gait, identifier: int, final: bool, scale: float = 1.0) -> dict:
    arrays = GaitArrays.of(ers210, [gait])
    limits = step_limits(ers210, arrays)
    return {
        "step_limits_id": identifier,
        "gait": gait.name,
        "final": final,
        "directions": limits.directions.tolist(),
        "length": {
            name: (scale * limits.length[0, n]).tolist() for n, name in enumerate(LEG_NAMES)
        },
        "largest": {"forward": [0.1, 0.0, 0.0]},
    }


class _Robot:
    """A robot client that counts its `get_step_limits` requests."""

    def __init__(self, ers210, gait) -> None:
        self.gait = gait
        self.info = {"robot": "ers210", "gait": gait.model_dump(mode="json"), "step_limits_id": 0}
        self.replies = {0: _reply(ers210, gait, 0, True)}
        self.current = 0
        self.asked = 0

    def get_step_limits(self):
        self.asked += 1
        return self.replies[self.current]

    def get_state(self):
        return {"gait_parameters": self.gait.model_dump(mode="json")}

    def list_gaits(self):
        return {"shipped": [self.gait.name], "saved": []}

    def close(self) -> None:
        pass


def test_step_limits_with_no_bound_in_a_direction_are_read_as_unbounded(ers210) -> None:
    """A gait the robot accepts can leave a direction unbounded: with β 0 no paw is ever on the
    floor, and the robot says `null` for every part of every largest command (it did; the
    studio could not read the reply and stopped following the robot's step limits)."""
    from quadgait.link.robot import step_limits_reply

    gait = gait_module.resolve(ers210.default_gait).replace(power_ratio=0.0)
    arrays = GaitArrays.of(ers210, [gait])
    reply = {"step_limits_id": 3, **step_limits_reply(arrays, step_limits(ers210, arrays), True)}
    assert None in reply["largest"]["forward"]  # as the robot sends it
    read = RobotStepLimits.from_reply(json.loads(json.dumps(reply)))
    assert read.id == 3 and read.gait == gait.name
    assert all(np.isinf(part) for part in read.largest["forward"] if part != 0.0)


def test_new_step_limits_are_fetched_once_announced_and_never_on_the_listener(
    monkeypatch, ers210, trot
) -> None:
    robot = _Robot(ers210, trot)
    monkeypatch.setattr(Session, "_connect", lambda self: robot)
    session = Session("127.0.0.1", 1)  # threads not started: the test calls the fetcher's step
    got = []
    session.on_step_limits = got.append
    session.fetch()
    assert robot.asked == 1 and session.step_limits.id == 0
    np.testing.assert_allclose(
        session.settled_step_limits().length[0, 2], robot.replies[0]["length"]["rl"]
    )
    # A gait switch: telemetry announces the provisional limits (the previous gait's) ...
    robot.replies[1] = {**robot.replies[0], "step_limits_id": 1, "final": False}
    robot.current = 1
    session._on_telemetry({"frame": 10, "step_limits_id": 1})
    assert robot.asked == 1  # the listener only noted it
    assert session.settled_step_limits() is None  # newer ones announced
    session.fetch()
    assert robot.asked == 2 and session.step_limits.id == 1
    assert session.settled_step_limits() is None  # not the gait's own yet
    # ... then its own.
    robot.replies[2] = _reply(ers210, trot, 2, True, scale=0.8)
    robot.current = 2
    session._on_telemetry({"frame": 20, "step_limits_id": 2})
    session.fetch()
    session.fetch()  # nothing new announced: nothing asked
    assert robot.asked == 3 and [limits.id for limits in got] == [0, 1, 2]
    settled = session.settled_step_limits()
    assert isinstance(got[-1], RobotStepLimits) and got[-1].largest["forward"] == (0.1, 0.0, 0.0)
    np.testing.assert_allclose(settled.length[0, 0], robot.replies[2]["length"]["fl"])
    assert settled.length.shape == (1, 4, len(settled.directions))


# --- with the simulated robot ------------------------------------------------------------------


def test_the_studio_draws_the_robots_step_limits_without_computing_them(
    monkeypatch, ers210
) -> None:
    from quadgait.link import RobotClient
    from quadgait.studio import Studio
    from quadgait.studio.launch import SimulatedRobot

    computed = []
    original = feasibility.step_limits

    def counted(*arguments, **options):
        computed.append(arguments)
        return original(*arguments, **options)

    # Every way into the step limits from the studio's modules (the robot is another process).
    for module in (feasibility, plots, figures, figure_panel):
        if hasattr(module, "step_limits"):
            monkeypatch.setattr(module, "step_limits", counted)
    with tempfile.TemporaryDirectory() as gaits:
        robot = SimulatedRobot(port=0, gaits_dir=gaits)
        studio = Studio("127.0.0.1", robot.port, port=0)
        client = RobotClient("127.0.0.1", robot.port, name="test")
        try:

            def drawn_as_robot() -> bool:
                reply = client.get_step_limits()
                shown = studio.session.step_limits
                if not reply["final"] or shown is None or shown.id != reply["step_limits_id"]:
                    return False
                arrays = GaitArrays.of(ers210, [studio.session.gait])
                expected = plots.step_outlines(arrays, RobotStepLimits.from_reply(reply).limits)
                lines = [t for t in studio.figures.steps_plot.figure.data if t.mode == "lines"]
                front_left = [t for t in lines if t.name == plots.LEG_LABELS["fl"]]
                return bool(front_left) and np.allclose(front_left[0].y, expected[0, :, 0])

            _eventually(drawn_as_robot, 20.0)
            first = client.get_step_limits()["step_limits_id"]
            studio.session.outbox.put(gait={"front_lift": 0.02})  # as a slider does
            _eventually(lambda: client.get_step_limits()["step_limits_id"] >= first + 2, 10.0)
            _eventually(drawn_as_robot, 10.0)
            assert computed == []
        finally:
            client.close()
            studio.close()
            robot.close()


def _eventually(check, seconds: float) -> None:
    """Wait until `check()` holds: `seconds` on an idle machine, at least a minute (a liveness
    deadline: machines that run the suite are shared and loaded)."""
    seconds = max(seconds, 60.0)
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.1)
    raise AssertionError(f"not within {seconds} s")


def test_figures_left_waiting_for_the_limits_catch_up_once_they_settle(ers210, trot, limits):
    """After a gait change the robot's limits are not yet settled: the step figure must not
    stay on the previous gait when the limits come without another request."""
    shown = _Shown(trot, limits)
    panel, _ = _panel(ers210, shown)
    try:
        panel.draw()
        other = trot.replace(name="other", front_height=trot.front_height - 0.01)
        shown.gait, shown.limits = other, None  # switched; the limits not yet the new gait's
        panel.request()
        time.sleep(4 * figure_panel.FIGURE_DELAY)
        assert "other" not in panel.steps_plot.figure.to_json()
        shown.limits = step_limits(ers210, GaitArrays.of(ers210, [other]))  # settled, unasked
        deadline = time.monotonic() + 30
        while "other" not in panel.steps_plot.figure.to_json() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "other" in panel.steps_plot.figure.to_json()
    finally:
        panel.close()
