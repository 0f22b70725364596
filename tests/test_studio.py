"""The studio's parts that need no browser: sliders, live telemetry, addresses, the outbox, CLI.

The page itself is tested in a real browser (`test_studio_browser.py`); here are the pieces it
is built from, each fast: which sliders a robot gets and whether a shipped gait fits on them,
the speed, attitude and servo use measured from telemetry, the `--robot` address, the queue
between the page's callbacks and the robot, and the `quadgait studio` command's errors.
"""

from __future__ import annotations

import contextlib
import socket
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from quadgait import gait as gait_module
from quadgait import plots, robots
from quadgait.cli import main
from quadgait.command import COMMAND_BOUNDS
from quadgait.gait import BOUNDS, ROBOT_LIMITS
from quadgait.link.client import RobotError
from quadgait.studio import scene
from quadgait.studio.controls import (
    BOX_CHARACTERS,
    COMMAND_RANGES,
    Parameter,
    accepted_range,
    parameters,
    refusal_text,
    with_limits,
)
from quadgait.studio.keys import KEY_SPEEDS, HeldKeys
from quadgait.studio.launch import LISTENING, ensure_free, parse_address
from quadgait.studio.live import SPEED_WINDOW, LiveData
from quadgait.studio.panel import ControlPanel
from quadgait.studio.session import REFUSAL_SHOWN, Outbox, Session

FRAME = 1.0 / 30.0  # the studio's telemetry rate


@pytest.fixture(scope="module")
def ers210() -> robots.Robot:
    return robots.load("ers210")


@pytest.fixture(scope="module")
def go1() -> robots.Robot:
    return robots.load("go1")


def shipped_gaits_for(robot: robots.Robot) -> list[gait_module.Gait]:
    """Every shipped gait inside this robot's gait limits (`gait.check`)."""
    gaits = [gait_module.load(path) for path in gait_module.gait_files()]
    accepted = []
    for gait in gaits:
        with contextlib.suppress(gait_module.GaitError):
            gait_module.check(gait, robot)
            accepted.append(gait)
    return accepted


def by_label(robot: robots.Robot) -> dict[str, Parameter]:
    return {parameter.label: parameter for parameter in parameters(robot)}


# --- controls: the sliders ------------------------------------------------------------------------


def test_every_gait_parameter_has_one_slider_and_the_feet_two_each(ers210) -> None:
    listed = parameters(ers210)
    fields = [parameter.field for parameter in listed]
    assert set(BOUNDS) <= set(fields)
    assert set(fields) == {*BOUNDS, "front_foot", "back_foot"}
    for field in BOUNDS:
        assert fields.count(field) == 1, field
    for foot in ("front_foot", "back_foot"):
        coordinates = [p.coordinate for p in listed if p.field == foot]
        assert sorted(coordinates) == [0, 1]
    # The page keys its sliders by Parameter and shows them by label: both must be unique.
    assert len(set(listed)) == len(listed)
    assert len({p.label for p in listed}) == len(listed)
    for parameter in listed:
        assert parameter.low < parameter.high and parameter.step > 0, parameter.label


def test_height_lift_and_period_ranges_come_from_the_robot_file(ers210) -> None:
    sliders = {p.field: p for p in parameters(ers210) if p.coordinate is None}
    limits = ers210.gait_limits
    for field in ("front_height", "back_height"):
        slider = sliders[field]
        assert slider.scale == 1000.0
        assert (slider.low, slider.high) == pytest.approx(np.multiply(limits.height, 1000))
        assert (slider.low, slider.high) == pytest.approx((50.0, 150.0))  # paper §5, in mm
    for field in ("front_lift", "back_lift"):
        slider = sliders[field]
        assert slider.scale == 1000.0
        assert (slider.low, slider.high) == pytest.approx((0.0, 35.0))  # paper §5, in mm
    period = sliders["period"]
    assert period.scale == 1.0
    assert (period.low, period.high) == pytest.approx(limits.period)


def test_go1_sliders_take_the_go1_ranges(go1) -> None:
    sliders = by_label(go1)
    assert (sliders["FH front height mm"].low, sliders["FH front height mm"].high) == (
        pytest.approx(150.0),
        pytest.approx(380.0),
    )
    assert sliders["BackZ rear lift mm"].high == pytest.approx(110.0)
    assert sliders["period s"].low == pytest.approx(0.2)


def test_sliders_show_the_trot_in_the_papers_units(ers210) -> None:
    trot = gait_module.preset("trot")
    shown = {label: parameter.shown(trot) for label, parameter in by_label(ers210).items()}
    assert shown["FH front height mm"] == 110.0
    assert shown["BH rear height mm"] == 125.0
    assert shown["β power ratio"] == 0.4
    assert shown["φ diagonal phase"] == 0.0
    assert shown["α left–right phase"] == 0.5
    assert shown["period s"] == 0.4
    assert shown["FrontZ front lift mm"] == 10.0
    assert shown["front foot x mm"] == -5.0
    assert shown["front foot y mm"] == 12.0
    assert shown["rear foot x mm"] == -15.0


def test_number_boxes_show_values_whole_rounded_to_a_sensible_step(ers210) -> None:
    """A tuned trot has five decimals (period 0.20357 s); its boxes show six characters at
    most: the period to 1 ms, shares to 0.001, lengths to 0.01 mm."""
    tuned = gait_module.preset("ers210-trot").replace(
        period=0.20357, swing_rise=0.28415, front_height=0.13403
    )
    far = tuned.replace(front_foot=[-0.123456, 0.0123456])
    for gait in (tuned, far):
        shown = {label: parameter.shown(gait) for label, parameter in by_label(ers210).items()}
        for label, value in shown.items():
            assert len(f"{value:g}") <= BOX_CHARACTERS, (label, value)
    shown = {label: parameter.shown(tuned) for label, parameter in by_label(ers210).items()}
    assert shown["period s"] == 0.204
    assert shown["swing rise (share of swing)"] == 0.284
    assert shown["FH front height mm"] == 134.03
    assert by_label(ers210)["front foot x mm"].shown(far) == -123.5


def test_every_shipped_ers210_gait_fits_on_the_sliders(ers210) -> None:
    gaits = shipped_gaits_for(ers210)
    assert {g.name for g in gaits} >= set(gait_module.PRESET_NAMES)
    for gait in gaits:
        for parameter in parameters(ers210):
            value = parameter.shown(gait)
            assert parameter.low <= value <= parameter.high, (gait.name, parameter.label, value)


def test_the_go1_trot_fits_on_the_sliders(go1) -> None:
    """The foot sliders scale with the leg: the Go1's trot stands its feet 80 mm outward."""
    trot = gait_module.resolve("go1-trot", go1)
    for parameter in parameters(go1):
        assert parameter.low <= parameter.shown(trot) <= parameter.high, parameter.label


# --- controls: the page's ranges are the robot's -------------------------------------------------


@pytest.mark.parametrize("name", ["ers210", "go1", "pupper"])
def test_every_slider_but_the_feet_spans_exactly_what_the_robot_accepts(name) -> None:
    """Each end is accepted by the robot's own validation (`gait.parse` with the robot: the
    format's bounds and the robot's gait limits), and a step beyond either end is refused."""
    robot = robots.load(name)
    base = gait_module.resolve(robot.default_gait, robot).model_dump()
    for parameter in parameters(robot):
        if parameter.coordinate is not None:
            continue
        low, high = accepted_range(parameter.field, robot)
        assert (parameter.low, parameter.high) == pytest.approx(
            (low * parameter.scale, high * parameter.scale)
        )
        for end in (low, high):
            gait_module.parse({**base, parameter.field: end}, robot)
        for beyond in (low - 1e-6, high + 1e-6):
            with pytest.raises(gait_module.GaitError):
                gait_module.parse({**base, parameter.field: beyond}, robot)


def test_the_page_takes_the_gait_limits_the_robot_reports(ers210) -> None:
    """The hello reply's `limits` (the robot's own table) replace the file's on the page."""
    reported = {"height": [0.06, 0.12], "lift": [0.0, 0.02], "period": [0.1, 2.0]}
    sliders = by_label(with_limits(ers210, reported))
    assert (sliders["FH front height mm"].low, sliders["FH front height mm"].high) == (
        pytest.approx(60.0),
        pytest.approx(120.0),
    )
    assert sliders["FrontZ front lift mm"].high == pytest.approx(20.0)
    assert (sliders["period s"].low, sliders["period s"].high) == (0.1, 2.0)
    assert with_limits(ers210, None) is ers210  # a robot that does not say: its file's


def test_beta_offers_every_power_ratio_a_gait_may_have(ers210) -> None:
    beta = by_label(ers210)["β power ratio"]
    assert (beta.low, beta.high) == BOUNDS["power_ratio"][1:3]
    assert beta.low <= 0.99 <= beta.high


def test_the_robot_limits_table_is_the_one_gait_check_applies(ers210) -> None:
    for field, limit in ROBOT_LIMITS.items():
        low, high = getattr(ers210.gait_limits, limit)
        assert accepted_range(field, ers210) == (
            max(low, BOUNDS[field][1]),
            min(high, BOUNDS[field][2]),
        )
    trot = gait_module.preset("trot")
    for field in set(BOUNDS) - set(ROBOT_LIMITS):  # no robot limit: only the format's bounds
        gait_module.check(trot.replace(**{field: BOUNDS[field][2]}), ers210)


def test_the_drive_sliders_lie_within_the_commands_the_robot_accepts() -> None:
    for axis, (low, high, step) in COMMAND_RANGES.items():
        assert -COMMAND_BOUNDS[axis].limit <= low < 0 < high <= COMMAND_BOUNDS[axis].limit
        assert 0 < step < high


# --- controls: a refusal in the page's words ------------------------------------------------------


def test_a_refusal_names_the_field_as_the_page_shows_it_in_mm(ers210) -> None:
    message = (
        "gait 'trot' does not suit ers210:\n"
        "  front_height (FH) = 0.2 m is outside the ers210 range 0.05 to 0.15 m"
    )
    text = refusal_text(ers210, {"front_height": 0.2}, "front_height", message)
    assert text.startswith("FH front height 200 mm: ")
    assert "50 to 150 mm" in text and "0.05" not in text and " m " not in f"{text} "


def test_a_refusal_of_a_combination_starts_with_what_was_asked(ers210) -> None:
    message = (
        "gait 'trot': leg fl cannot step in place: its stroke centre or lifted paw is out of "
        "reach at this body height and foot position"
    )
    text = refusal_text(ers210, {"front_height": 0.15}, "gait", message)
    assert text == (
        "FH front height 150 mm: leg fl cannot step in place: its stroke centre or lifted paw "
        "is out of reach at this body height and foot position"
    )


def test_a_refusal_of_a_target_lead_speaks_milliseconds(ers210) -> None:
    message = "invalid gait:\n  front_lead: 0.3 s is outside 0 to 0.2 s (got 0.3)"
    text = refusal_text(ers210, {"front_lead": 0.3}, "front_lead", message)
    assert text == "front target lead 300 ms: front_lead: 300 ms is outside 0 to 200 ms"


def test_a_refusal_of_a_foot_gives_both_coordinates_in_mm(ers210) -> None:
    message = "invalid gait:\n  back_foot: each coordinate must be within ±0.5 m (got [0.0, 0.6])"
    text = refusal_text(ers210, {"back_foot": [0.0, 0.6]}, "back_foot", message)
    assert text == "rear foot x 0 mm, y 600 mm: back_foot: each coordinate must be within ±500 mm"


def test_a_refused_action_keeps_the_robots_words(ers210) -> None:
    assert refusal_text(ers210, {}, "name", "unknown gait 'nope'") == "unknown gait 'nope'"
    # Speeds are not lengths: m/s stays as the robot says it.
    assert "0.3 m/s" in refusal_text(ers210, {}, None, "at most 0.3 m/s here")


# --- panel: slider and key wiring, without a page -------------------------------------------------


class _Event:
    """A viser GUI event: `client` is None when the studio itself set the value."""

    def __init__(self, by_a_person: bool = True) -> None:
        self.client = object() if by_a_person else None


def _page(robot: robots.Robot, gait: gait_module.Gait) -> SimpleNamespace:
    """Just enough of a `ControlPanel` for its slider code: fake sliders, a real outbox."""
    page = SimpleNamespace(
        sliders={p: SimpleNamespace(value=0.0, min=p.low, max=p.high) for p in parameters(robot)},
        stroke_shape=SimpleNamespace(value=""),
        step_limit=SimpleNamespace(value=""),
        preset=SimpleNamespace(options=list(gait_module.PRESET_NAMES), value=""),
        gait_name=SimpleNamespace(value=""),
        _shown_name="",
        outbox=Outbox(),
        gait=gait,
    )
    ControlPanel.show(page, gait)  # the robot's gait onto the sliders, as the page does
    return page


def _move(page: SimpleNamespace, label: str, value: float, by_a_person: bool = True) -> None:
    parameter = next(p for p in page.sliders if p.label == label)
    page.sliders[parameter].value = value
    ControlPanel._slider_callback(page, parameter)(_Event(by_a_person))


def test_a_slider_sends_its_value_in_si_units(ers210) -> None:
    page = _page(ers210, gait_module.preset("trot"))
    _move(page, "FH front height mm", 120.0)
    _move(page, "β power ratio", 0.55)
    changes, command, actions = page.outbox.take(timeout=0.1)
    assert changes == {"front_height": pytest.approx(0.120), "power_ratio": pytest.approx(0.55)}
    assert command is None and actions == []


def test_the_swing_profile_and_step_fraction_sliders_send_what_the_robot_takes(ers210) -> None:
    trot = gait_module.preset("trot")
    page = _page(ers210, trot)
    _move(page, "swing rise (share of swing)", 0.3)
    _move(page, "swing fall (share of swing)", 0.2)
    _move(page, "swing lead (share of swing)", 0.1)
    _move(page, "step fraction (share of step limit)", 0.8)
    _move(page, "front target lead ms", 12.0)
    _move(page, "rear target lead ms", 8.0)
    changes, _, _ = page.outbox.take(timeout=0.1)
    wanted = {
        "swing_rise": 0.3,
        "swing_fall": 0.2,
        "swing_lead": 0.1,
        "step_fraction": 0.8,
        "front_lead": 0.012,
        "back_lead": 0.008,
    }
    assert changes == pytest.approx(wanted)
    # The robot applies a change as `replace` on its gait, checked against its own ranges.
    changed = gait_module.parse(trot.replace(**changes), ers210)
    assert {field: getattr(changed, field) for field in wanted} == pytest.approx(wanted)


def test_the_trapezoid_sliders_say_they_shape_only_the_trapezoid(ers210) -> None:
    sliders = {p.field: p for p in parameters(ers210)}
    for field in ("swing_rise", "swing_fall", "swing_lead"):
        assert "trapezoid swing only" in sliders[field].hint, field
    for field in ("swing_rise", "swing_fall", "swing_lead", "step_fraction"):
        low, high = BOUNDS[field][1:3]
        assert (sliders[field].low, sliders[field].high, sliders[field].scale) == (low, high, 1.0)


@pytest.mark.parametrize(
    ("dropdown", "field", "choice"),
    [("step_limit", "step_limit", "reach"), ("stroke_shape", "stroke", "trapezoid")],
)
def test_a_dropdown_sends_its_choice(ers210, dropdown, field, choice) -> None:
    page = _page(ers210, gait_module.preset("trot"))
    dropdown = getattr(page, dropdown)
    dropdown.value = choice
    ControlPanel._choice_callback(page, field, dropdown)(_Event(by_a_person=False))
    assert page.outbox.take(timeout=0.01) is None  # the studio showing the robot's value
    ControlPanel._choice_callback(page, field, dropdown)(_Event())
    changes, _, _ = page.outbox.take(timeout=0.1)
    assert changes == {field: choice}
    assert getattr(gait_module.parse(page.gait.replace(**changes), ers210), field) == choice


def test_the_step_limit_dropdown_shows_the_robots_gait(ers210) -> None:
    reach = gait_module.preset("trot").replace(step_limit="reach")
    page = _page(ers210, reach)
    assert page.step_limit.value == "reach"
    ControlPanel.show(page, gait_module.preset("trot"))
    assert page.step_limit.value == "joint_speed"


def test_a_foot_slider_sends_both_coordinates_keeping_the_other(ers210) -> None:
    page = _page(ers210, gait_module.preset("trot"))
    _move(page, "front foot x mm", 10.0)
    changes, _, _ = page.outbox.take(timeout=0.1)
    assert changes == {"front_foot": [pytest.approx(0.010), pytest.approx(0.012)]}


def test_values_the_studio_sets_itself_are_not_sent_back(ers210) -> None:
    page = _page(ers210, gait_module.preset("trot"))
    _move(page, "β power ratio", 0.6, by_a_person=False)
    assert page.outbox.take(timeout=0.01) is None


def test_moving_a_go1_foot_x_slider_keeps_the_feet_80_mm_outward(go1) -> None:
    page = _page(go1, gait_module.resolve("go1-trot", go1))
    _move(page, "front foot x mm", 5.0)
    changes, _, _ = page.outbox.take(timeout=0.1)
    assert changes["front_foot"] == [pytest.approx(0.005), pytest.approx(0.080)]


def test_the_page_shows_the_robots_value_beyond_a_slider_widening_it(ers210) -> None:
    """Never clipped: a foot the robot has 90 mm forward shows 90 mm, on a wider slider."""
    gait = gait_module.preset("trot").replace(front_foot=[0.09, 0.012], power_ratio=0.99)
    page = _page(ers210, gait)
    foot = next(p for p in page.sliders if p.label == "front foot x mm")
    assert page.sliders[foot].value == 90.0 and page.sliders[foot].max >= 90.0
    beta = next(p for p in page.sliders if p.label == "β power ratio")
    assert page.sliders[beta].value == 0.99


def _gait_page(gait: gait_module.Gait) -> SimpleNamespace:
    page = SimpleNamespace(
        gait=gait,
        preset=SimpleNamespace(options=["walk"], value="walk"),
        why_not=SimpleNamespace(content="", visible=False),
    )
    return page


def test_the_gait_dropdown_offers_only_what_this_robot_can_walk() -> None:
    page = _gait_page(gait_module.preset("trot"))
    listing = {
        "shipped": ["bound", "go1-trot", "trot", "walk"],
        "saved": ["mine"],
        "gaits": [
            {"name": "bound", "source": "shipped", "walkable": False, "why_not": "falls over"},
            {"name": "go1-trot", "source": "shipped", "walkable": False, "why_not": "FH 300 mm"},
            {"name": "mine", "source": "saved", "walkable": True, "why_not": ""},
            {"name": "trot", "source": "shipped", "walkable": True, "why_not": ""},
            {"name": "walk", "source": "shipped", "walkable": True, "why_not": ""},
        ],
    }
    ControlPanel.set_gait_names(page, listing)
    assert page.preset.options == ["walk", "trot", "mine"]  # presets first, then the others
    assert page.preset.value == "trot"
    assert page.why_not.visible
    assert "<summary>not for this robot (2)</summary>" in page.why_not.content
    assert "**go1-trot**: FH 300 mm" in page.why_not.content
    assert "**bound**: falls over" in page.why_not.content
    # The robot's reasons in the page's units.
    ControlPanel.set_gait_names(
        page,
        {
            **listing,
            "gaits": [
                {
                    "name": "go1-trot",
                    "source": "shipped",
                    "walkable": False,
                    "why_not": "gait 'go1-trot' does not suit ers210:\n  front_height (FH) = "
                    "0.3 m is outside the ers210 range 0.05 to 0.15 m",
                }
            ],
        },
    )
    assert (
        "\n- **go1-trot**: front_height (FH) = 300 mm is outside the ers210 range 50 to 150 mm\n"
    ) in page.why_not.content


def test_a_robot_that_does_not_say_what_it_can_walk_offers_all_its_gaits() -> None:
    page = _gait_page(gait_module.preset("trot"))
    ControlPanel.set_gait_names(page, {"shipped": ["ers210-trot", "trot"], "saved": ["mine"]})
    assert page.preset.options[: len(gait_module.PRESET_NAMES)] == list(gait_module.PRESET_NAMES)
    assert {"ers210-trot", "mine"} <= set(page.preset.options)
    assert not page.why_not.visible


def _drive_page() -> tuple[SimpleNamespace, list, list]:
    sent, notes = [], []
    page = SimpleNamespace(
        drive={axis: SimpleNamespace(value=0.0) for axis in COMMAND_RANGES},
        _drive=lambda *command: sent.append(command),
        _notify=lambda *note: notes.append(note),
        _driving=threading.RLock(),
    )
    return page, sent, notes


def test_a_typed_command_beyond_its_slider_is_brought_to_the_end_and_said() -> None:
    page, sent, notes = _drive_page()
    page.drive["vy"].value = 0.5  # typed in the box; the slider spans ±0.3 m/s
    ControlPanel._drive_callback(page, _Event())
    assert sent == [(0.0, COMMAND_RANGES["vy"][1], 0.0)]
    assert page.drive["vy"].value == COMMAND_RANGES["vy"][1]  # the page shows what was sent
    title, body, colour, _ = notes[0]
    assert "vy 0.5 m/s is beyond the Drive range" in title and "sent 0.3 m/s" in title
    assert "step limits" in body and colour == "orange"


def test_a_drive_change_sends_the_newest_values_and_writes_none_back() -> None:
    """Values read under the lock, at the time of sending: a callback that comes late sends
    the newest command, and never puts older values back on the sliders."""

    class Recording(SimpleNamespace):
        def __setattr__(self, name, value):
            if name == "value" and "value" in self.__dict__:
                written.append(value)
            super().__setattr__(name, value)

    written: list = []
    page, sent, _ = _drive_page()
    page.drive = {axis: Recording(value=0.0) for axis in COMMAND_RANGES}
    page.drive["vx"].value = 0.2  # the page's two changes arrive before the first callback runs
    page.drive["wz"].value = 0.5
    written.clear()
    ControlPanel._drive_callback(page, _Event())  # the callback for vx
    ControlPanel._drive_callback(page, _Event())  # the callback for wz
    assert sent == [(0.2, 0.0, 0.5), (0.2, 0.0, 0.5)]
    assert written == []


def test_drive_callbacks_on_many_threads_leave_the_newest_command_last() -> None:
    page, sent, _ = _drive_page()
    threads = []
    for k in range(1, 41):
        page.drive["vx"].value = round(0.005 * k, 3)
        thread = threading.Thread(target=ControlPanel._drive_callback, args=(page, _Event()))
        thread.start()
        threads.append(thread)
    for thread in threads:
        thread.join()
    assert sent[-1] == (0.2, 0.0, 0.0)


def test_a_held_key_drives_its_axis_and_letting_go_brings_that_axis_to_zero() -> None:
    held = HeldKeys()
    w, s, q = ("W", None), ("S", None), ("Q", None)
    assert held.press(w) == ("vx", KEY_SPEEDS["vx"])
    assert held.press(q) == ("wz", KEY_SPEEDS["wz"])
    assert held.press(s) == ("vx", -KEY_SPEEDS["vx"])  # the newest key on an axis decides
    assert held.let_go(s) == ("vx", KEY_SPEEDS["vx"])  # W is still down
    assert held.let_go(w) == ("vx", 0.0)
    assert held.speed("wz") == KEY_SPEEDS["wz"]  # Q still turns
    held.clear()  # space
    assert held.let_go(q) is None  # Q comes up after space: nothing to change
    assert held.speed("wz") == 0.0


def test_keys_drive_one_axis_keeping_the_others_and_stay_inside_the_sliders() -> None:
    sent = []
    page = SimpleNamespace(
        drive={"vx": SimpleNamespace(value=0.38), "vy": SimpleNamespace(value=0.05)},
        drive_to=lambda *values: sent.append(values),
        _driving=threading.RLock(),
        held=HeldKeys(),
    )
    page.drive["wz"] = SimpleNamespace(value=0.0)
    page._drive_axis = lambda axis, value: ControlPanel._drive_axis(page, axis, value)
    ControlPanel._press(page, ("W", None))  # the slider's 0.38 becomes the key's speed
    assert sent[-1] == pytest.approx((KEY_SPEEDS["vx"], 0.05, 0.0))
    page.drive["vx"].value = KEY_SPEEDS["vx"]
    ControlPanel._let_go(page, ("W", None))
    assert sent[-1] == pytest.approx((0.0, 0.05, 0.0))  # vy kept
    ControlPanel._drive_axis(page, "wz", -9.0)
    assert sent[-1][2] == COMMAND_RANGES["wz"][0]  # brought into the slider


# --- live: what the telemetry says ----------------------------------------------------------------


def quaternion(yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """w x y z of the Z-Y-X rotation yaw, then pitch, then roll (REP-103), radians."""
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def message(
    time: float,
    xy=(0.0, 0.0),
    yaw: float = 0.0,
    pitch: float = 0.0,
    roll: float = 0.0,
    applied=(0.0, 0.0, 0.0),
    joint_speeds=None,
    torques=None,
) -> dict:
    """A telemetry message as the robot sends it (JSON lists)."""
    torso = [xy[0], xy[1], 0.1, *quaternion(yaw, pitch, roll)]
    return {
        "type": "telemetry",
        "time": time,
        "torso": [float(v) for v in torso],
        "joints": [0.0] * 12,
        "applied": list(applied),
        "joint_speeds": [0.0] * 12 if joint_speeds is None else list(joint_speeds),
        "torques": [0.0] * 12 if torques is None else list(torques),
    }


def walk_messages(forward: float, left: float, turn: float, heading: float, seconds: float):
    """A body walking `forward`, `left` m/s in its own frame while turning `turn` rad/s."""
    for k in range(round(seconds / FRAME) + 1):
        t = k * FRAME
        yaw = heading + turn * t
        if abs(turn) < 1e-12:
            c, s = np.cos(heading), np.sin(heading)
            xy = (t * (c * forward - s * left), t * (s * forward + c * left))
        else:  # the exact arc: d/dt of this is R(yaw) @ (forward, left)
            c0, s0, c, s = np.cos(heading), np.sin(heading), np.cos(yaw), np.sin(yaw)
            xy = (
                (forward * (s - s0) + left * (c - c0)) / turn,
                (-forward * (c - c0) + left * (s - s0)) / turn,
            )
        yield message(t, xy, yaw, applied=(forward, left, turn))


def test_moving_along_world_y_while_heading_left_is_forward_motion(ers210) -> None:
    live = LiveData(ers210)
    for telemetry in walk_messages(0.2, 0.0, 0.0, np.pi / 2, 2.0):
        sample = live.add(telemetry)
    assert telemetry["torso"][1] == pytest.approx(0.4)  # it really moved along world +y
    assert sample.measured == pytest.approx((0.2, 0.0, 0.0), abs=1e-9)
    assert sample.applied == (0.2, 0.0, 0.0)


@pytest.mark.parametrize(
    ("forward", "left", "heading"),
    [(0.0, 0.1, 0.0), (0.0, 0.1, np.pi), (-0.15, 0.05, -2.0), (0.1, -0.1, 0.7)],
)
def test_straight_motion_is_measured_in_the_body_frame(ers210, forward, left, heading) -> None:
    live = LiveData(ers210)
    for telemetry in walk_messages(forward, left, 0.0, heading, 1.5):
        sample = live.add(telemetry)
    assert sample.measured == pytest.approx((forward, left, 0.0), abs=1e-9)


@pytest.mark.parametrize("turn", [1.0, -1.5])
def test_turning_while_walking_gives_speed_and_turn_rate(ers210, turn) -> None:
    live = LiveData(ers210)
    for telemetry in walk_messages(0.15, 0.03, turn, 0.3, 3.0):
        sample = live.add(telemetry)
    # Over the 0.5 s window the chord is sin(Δ/2)/(Δ/2) of the arc: about 1 % short at 1 rad/s.
    assert sample.measured[2] == pytest.approx(turn, rel=1e-6)
    assert sample.measured[:2] == pytest.approx((0.15, 0.03), rel=0.04, abs=2e-3)


def test_turning_through_half_a_turn_keeps_a_steady_turn_rate(ers210) -> None:
    """The heading wraps from +180° to -180° on the way: the measured rate must not jump."""
    live = LiveData(ers210)
    rates = []
    for telemetry in walk_messages(0.0, 0.0, 1.2, np.radians(150), 4.0):
        rates.append(live.add(telemetry).measured[2])
    warmed = rates[round(SPEED_WINDOW / FRAME) :]
    assert np.allclose(warmed, 1.2, rtol=1e-6)


def test_no_speed_is_measured_before_half_a_window_of_motion(ers210) -> None:
    live = LiveData(ers210)
    samples = [live.add(t) for t in walk_messages(0.2, 0.0, 0.5, 0.0, 0.2)]
    assert all(s.measured == (0.0, 0.0, 0.0) for s in samples)


def test_roll_and_pitch_are_degrees_of_the_torso_tilt(ers210) -> None:
    live = LiveData(ers210)
    sample = live.add(message(0.0, yaw=2.5, pitch=np.radians(-7.0), roll=np.radians(12.0)))
    assert sample.roll == pytest.approx(12.0)
    assert sample.pitch == pytest.approx(-7.0)
    level = live.add(message(0.1, yaw=-1.0))
    assert (level.roll, level.pitch) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_servo_use_is_the_worst_joint_against_its_own_limit(go1) -> None:
    # Go1: abductor and hip 23.7 N·m, knee 35.55 N·m; hip 30.1 rad/s, knee 20.06 rad/s.
    assert go1.joint_array("max_torque")[0].tolist() == [23.7, 23.7, 35.55]
    live = LiveData(go1)
    torques = np.zeros(12)
    torques[2] = 30.0  # a knee at 84 % of its stall torque
    torques[4] = -22.0  # a hip at 93 % of its own, in the other direction
    speeds = np.zeros(12)
    speeds[1] = 15.05  # a hip at half its limit
    speeds[11] = -18.054  # a knee at 90 % of its lower limit
    sample = live.add(message(0.0, joint_speeds=speeds, torques=torques))
    assert sample.torque_use == pytest.approx(100 * 22.0 / 23.7)
    assert sample.speed_use == pytest.approx(90.0)


def test_servo_use_of_the_ers210(ers210) -> None:
    max_speed = ers210.joint_array("max_speed").ravel()
    max_torque = ers210.joint_array("max_torque").ravel()
    live = LiveData(ers210)
    sample = live.add(message(0.0, joint_speeds=0.25 * max_speed, torques=-0.4 * max_torque))
    assert sample.speed_use == pytest.approx(25.0)
    assert sample.torque_use == pytest.approx(40.0)


def test_telemetry_without_speeds_or_torques_counts_as_no_use(ers210) -> None:
    live = LiveData(ers210)
    telemetry = message(0.0)
    telemetry["joint_speeds"] = telemetry["torques"] = None
    sample = live.add(telemetry)
    assert (sample.speed_use, sample.torque_use) == (0.0, 0.0)


def test_telemetry_without_a_torso_gives_no_sample(ers210) -> None:
    live = LiveData(ers210)
    telemetry = message(0.0)
    telemetry["torso"] = None  # a backend that does not know the body's pose
    assert live.add(telemetry) is None
    del telemetry["torso"]
    assert live.add(telemetry) is None
    assert len(live.samples) == 0


def test_history_keeps_only_the_last_seconds(ers210) -> None:
    live = LiveData(ers210, history=2.0)
    for telemetry in walk_messages(0.1, 0.0, 0.0, 0.0, 6.0):
        live.add(telemetry)
    times = [s.time for s in live.samples]
    assert times[-1] == pytest.approx(6.0)
    assert times[0] >= 6.0 - 2.0 - 1e-9
    assert times[0] < 6.0 - 2.0 + FRAME
    assert len(times) == pytest.approx(2.0 / FRAME + 1, abs=1)


def test_a_clock_that_starts_again_clears_the_window(ers210) -> None:
    """After a reset the robot's time begins at 0 and its body stands at the origin again."""
    live = LiveData(ers210)
    for telemetry in walk_messages(0.2, 0.0, 0.0, 0.0, 3.0):
        live.add(telemetry)
    assert len(live.samples) > 50
    samples = [live.add(message(k * FRAME)) for k in range(30)]  # standing still at the origin
    assert len(live.samples) == 30
    assert live.samples[0].time == 0.0
    # The jump back to the origin must not show as a speed: every window starts after it.
    assert all(s.measured == pytest.approx((0.0, 0.0, 0.0), abs=1e-12) for s in samples)


def test_clear_empties_the_history(ers210) -> None:
    live = LiveData(ers210)
    for telemetry in walk_messages(0.2, 0.0, 0.0, 0.0, 1.0):
        live.add(telemetry)
    live.clear()
    assert len(live.samples) == 0
    assert all(len(column) == 0 for column in live.series("roll", "measured_vx"))


def test_series_are_columns_of_equal_length_ending_now(ers210) -> None:
    live = LiveData(ers210)
    names = ("applied_vx", "measured_vx", "applied_vy", "measured_wz", "roll", "torque_use")
    empty = live.series(*names)
    assert len(empty) == len(names) + 1 and all(len(column) == 0 for column in empty)
    for telemetry in walk_messages(0.12, -0.04, 0.0, 1.0, 2.0):
        live.add(telemetry)
    columns = live.series(*names)
    assert len(columns) == len(names) + 1
    assert {len(column) for column in columns} == {len(live.samples)}
    time_column, applied_vx, measured_vx, applied_vy, measured_wz, roll, torque = columns
    assert time_column[-1] == 0.0
    assert time_column[0] == pytest.approx(-2.0)
    assert np.all(np.diff(time_column) > 0)
    assert np.all(applied_vx == 0.12) and np.all(applied_vy == -0.04)
    assert measured_vx[-1] == pytest.approx(0.12)
    assert np.allclose(measured_wz, 0.0) and np.allclose(roll, 0.0) and np.all(torque == 0.0)


# --- launch: the --robot address ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "address"),
    [
        ("127.0.0.1:7710", ("127.0.0.1", 7710)),
        ("robot.local:7711", ("robot.local", 7711)),
        (":7710", ("127.0.0.1", 7710)),
        ("7710", ("127.0.0.1", 7710)),
        ("[::1]:7710", ("::1", 7710)),
        ("10.0.0.2:65535", ("10.0.0.2", 65535)),
        ("10.0.0.2:1", ("10.0.0.2", 1)),
    ],
)
def test_robot_addresses(text, address) -> None:
    assert parse_address(text) == address


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("host:abc", "HOST:PORT"),
        ("host:", "HOST:PORT"),
        ("nonsense", "HOST:PORT"),
        ("host:0", "1 to 65535"),
        ("host:70000", "1 to 65535"),
        ("host:-5", "1 to 65535"),
    ],
)
def test_bad_robot_addresses_name_the_option(text, expected) -> None:
    with pytest.raises(ValueError, match="--robot") as raised:
        parse_address(text)
    assert expected in str(raised.value)


def test_the_robots_announcement_gives_its_port() -> None:
    found = LISTENING.search("quadgait robot ers210 listening on 127.0.0.1:40123\n")
    assert found is not None and int(found.group(2)) == 40123


# --- session: the outbox between the page's callbacks and the sender ------------------------------


def test_outbox_keeps_the_newest_value_of_each_gait_field() -> None:
    outbox = Outbox()
    outbox.put(gait={"power_ratio": 0.3})
    outbox.put(gait={"period": 0.4})
    outbox.put(gait={"power_ratio": 0.5})
    assert outbox.take(timeout=0.1) == ({"power_ratio": 0.5, "period": 0.4}, None, [])
    assert outbox.take(timeout=0.01) is None


def test_outbox_keeps_only_the_newest_command_even_a_stop() -> None:
    outbox = Outbox()
    outbox.put(command=(0.2, 0.0, 0.0))
    outbox.put(command=(0.3, 0.1, 0.0))
    outbox.put(command=(0.0, 0.0, 0.0))  # a stop is a command too, not "nothing"
    changes, command, actions = outbox.take(timeout=0.1)
    assert (changes, command, actions) == ({}, (0.0, 0.0, 0.0), [])


def test_outbox_keeps_every_action_in_order() -> None:
    outbox = Outbox()
    outbox.put(action=("load", "pace"))
    outbox.put(gait={"period": 0.5}, action=("save", "mine"))
    outbox.put(action=("reset", None))
    outbox.put(action=("load", "pace"))
    changes, command, actions = outbox.take(timeout=0.1)
    assert actions == [("load", "pace"), ("save", "mine"), ("reset", None), ("load", "pace")]
    assert changes == {"period": 0.5} and command is None


def test_outbox_take_waits_then_gives_none_when_empty() -> None:
    outbox = Outbox()
    outbox.put(gait={})  # an empty change is no change
    start = time.monotonic()
    assert outbox.take(timeout=0.1) is None
    assert time.monotonic() - start >= 0.09  # it waited (how much longer is the machine's)


def test_outbox_take_wakes_as_soon_as_something_is_put() -> None:
    """Guards against a take that sleeps out its timeout: it would come back after 120 s, far
    past the 60 s that even a loaded machine needs to hand a put over."""
    outbox = Outbox()
    timer = threading.Timer(0.05, outbox.put, kwargs={"command": (0.1, 0.0, 0.0)})
    start = time.monotonic()
    timer.start()
    taken = outbox.take(timeout=120.0)
    timer.join()
    assert taken == ({}, (0.1, 0.0, 0.0), [])
    assert time.monotonic() - start < 60.0


def test_outbox_take_hands_over_its_dicts_and_starts_afresh() -> None:
    outbox = Outbox()
    outbox.put(gait={"period": 0.5})
    changes, _, _ = outbox.take(timeout=0.1)
    outbox.put(gait={"power_ratio": 0.4})
    assert changes == {"period": 0.5}  # what was taken is not changed by later puts
    assert outbox.take(timeout=0.1)[0] == {"power_ratio": 0.4}


# --- session: what the page is told about the robot's gait ----------------------------------------


class _FakeRobot:
    """A robot client that accepts every change but a front height of 150 mm."""

    def __init__(self) -> None:
        self.gait = gait_module.preset("trot")
        self.info = {"robot": "ers210", "gait": self.gait.model_dump(mode="json")}

    def set_gait(self, **changes):
        if changes.get("front_height") == 0.15:
            raise RobotError("invalid_gait", "gait 'trot': leg fl cannot step in place", "gait")
        self.gait = self.gait.replace(**changes)
        return {"gait": self.gait.model_dump(mode="json")}

    def load_gait(self, name):
        self.gait = gait_module.preset(name)
        return {"gait": self.gait.model_dump(mode="json")}

    def save_gait(self, name):
        return {"saved": name}

    def close(self) -> None:
        pass


class _SlowListRobot(_FakeRobot):
    """A robot whose first `list_gaits` answers too late (a loaded machine)."""

    def __init__(self) -> None:
        super().__init__()
        self.asked = 0
        self.info["step_limits_id"] = None

    def list_gaits(self):
        self.asked += 1
        if self.asked == 1:
            raise TimeoutError("no reply within 5 s")
        walkable = [{"name": "trot", "walkable": True}, {"name": "bound", "walkable": False}]
        return {"shipped": ["trot", "bound"], "saved": [], "gaits": walkable}

    def get_state(self):
        return {"gait_parameters": self.gait.model_dump(mode="json")}

    def get_step_limits(self):
        raise RobotError("not_supported", "no step limits here", None)


def test_the_gait_list_is_asked_again_until_the_robot_answers(monkeypatch) -> None:
    # Under load the studio's one ask at start timed out, and the page's dropdown kept every
    # preset (bound among them) for good (a fresh clone's browser test saw it).
    robot = _SlowListRobot()
    monkeypatch.setattr(Session, "_connect", lambda self: robot)
    session = Session("127.0.0.1", 1)  # threads not started: the test calls the fetcher's step
    got: list[dict] = []
    session.on_gait_names = got.append
    assert session.gait_names() is None  # the page is built without the robot's list
    session.fetch()
    assert robot.asked == 2 and [entry["name"] for entry in got[0]["gaits"]] == ["trot", "bound"]
    session.fetch()
    assert robot.asked == 2 and len(got) == 1  # known: not asked again
    assert session._reconnect()  # a robot that came back may have other gaits saved
    session.fetch()
    assert robot.asked == 3 and len(got) == 2


@pytest.fixture
def session(monkeypatch) -> Session:
    monkeypatch.setattr(Session, "_connect", lambda self: _FakeRobot())
    return Session("127.0.0.1", 1)  # its threads are not started: the tests call its steps


def test_a_refusal_is_kept_until_a_later_change_passes(session) -> None:
    session._send_gait({"front_height": 0.15})
    refusal = session.current_refusal()
    assert refusal is not None and refusal.asked == {"front_height": 0.15}
    assert refusal.error.field == "gait"
    session._send_gait({"power_ratio": 0.45})
    assert session.current_refusal() is None


def test_a_refusal_is_no_longer_shown_after_some_seconds(session) -> None:
    session._send_gait({"front_height": 0.15})
    at = session.refusal.at
    assert session.current_refusal(at + REFUSAL_SHOWN - 1) is not None
    assert session.current_refusal(at + REFUSAL_SHOWN + 1) is None


def test_a_gait_is_modified_once_changed_and_not_once_loaded_or_saved(session) -> None:
    assert not session.modified  # as the robot had it when the studio connected
    session._send_gait({"power_ratio": 0.45})
    assert session.modified
    session._act("save", "mine")
    assert not session.modified
    session._send_gait({"power_ratio": 0.5})
    session._act("load", "pace")
    assert session.gait.name == "pace" and not session.modified


def test_a_gait_from_a_file_counts_as_loaded(session) -> None:
    mine = gait_module.preset("pace").replace(name="my-pace", beta=0.55)
    session._act("file", mine.model_dump(mode="json"))
    assert session.gait.name == "my-pace" and not session.modified


def test_only_a_walk_command_counts_as_driving(session) -> None:
    session.set_command(0.0, 0.0, 0.0)
    assert not session.driven
    session.set_command(0.1, 0.0, 0.0)
    session.set_command(0.0, 0.0, 0.0)
    assert session.driven


# --- the command line -----------------------------------------------------------------------------


@pytest.fixture
def busy_port():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        yield taken.getsockname()[1]


def test_a_port_in_use_is_refused_naming_it_and_its_option(busy_port) -> None:
    with pytest.raises(OSError, match=f"port {busy_port} is in use.*--robot-port"):
        ensure_free("127.0.0.1", busy_port, "--robot-port")
    ensure_free("127.0.0.1", 0, "--port")  # 0: any free port


@pytest.mark.parametrize("option", ["--port", "--robot-port"])
def test_studio_on_a_port_in_use_says_so_and_serves_nothing(capsys, busy_port, option) -> None:
    """Refused, not moved to the next port: a page or a script would find someone else."""
    other = "--robot-port" if option == "--port" else "--port"
    status = main(["studio", option, str(busy_port), other, "0"])
    captured = capsys.readouterr()
    assert status == 2
    assert f"port {busy_port} is in use" in captured.err and option in captured.err
    assert "Traceback" not in captured.err
    assert "open http" not in captured.out


def test_studio_help_names_its_options(capsys) -> None:
    with pytest.raises(SystemExit) as exited:
        main(["studio", "--help"])
    assert exited.value.code == 0
    out = capsys.readouterr().out
    for option in ("--robot", "--port", "--host", "--model", "--gait", "--token", "--light"):
        assert option in out
    assert "without a GPU" in " ".join(out.split())  # what --light plain is for


@pytest.mark.parametrize("command", [["studio"], ["replay", "run.mcap"]])
def test_a_light_the_studio_does_not_have_is_refused_naming_the_choices(capsys, command) -> None:
    with pytest.raises(SystemExit) as exited:
        main([*command, "--light", "dim"])
    assert exited.value.code == 2
    err = capsys.readouterr().err
    assert "--light" in err and "'dim'" in err and "full" in err and "plain" in err


def test_studio_with_a_bad_robot_address_says_so(capsys) -> None:
    status = main(["studio", "--robot", "nonsense"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("quadgait: error: ")
    assert "--robot must be HOST:PORT" in err and "'nonsense'" in err
    assert "Traceback" not in err


def test_studio_with_a_bad_robot_port_says_so(capsys) -> None:
    assert main(["studio", "--robot", "127.0.0.1:70000"]) == 2
    assert "--robot port must be 1 to 65535; got 70000" in capsys.readouterr().err


def closed_port() -> int:
    """A loopback port nothing listens on (it was free a moment ago)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.parametrize("port", [1, None])
def test_studio_with_no_robot_there_fails_fast_and_clearly(capsys, port) -> None:
    port = port or closed_port()
    result = {}

    def studio() -> None:
        result["status"] = main(["studio", "--robot", f"127.0.0.1:{port}", "--port", "0"])

    thread = threading.Thread(target=studio, daemon=True)
    thread.start()
    thread.join(60.0)  # a liveness deadline: it gives up at once, with no retries to wait out
    assert not thread.is_alive(), "quadgait studio hung with no robot to reach"
    captured = capsys.readouterr()
    assert result["status"] == 2
    assert f"cannot reach the robot at 127.0.0.1:{port}" in captured.err
    assert "quadgait robot" in captured.err  # says how to start one
    assert "Traceback" not in captured.err
    assert "open http" not in captured.out  # no page was served


# --- scene ----------------------------------------------------------------------------------------


def test_the_3d_view_colours_each_leg_as_the_figures_do() -> None:
    assert set(scene.LEG_COLOURS) == set(plots.LEG_COLOURS) == set(robots.LEG_NAMES)
    for name, rgb in scene.LEG_COLOURS.items():
        assert "#{:02x}{:02x}{:02x}".format(*rgb) == plots.LEG_COLOURS[name].lower(), name


# --- the main job: `quadgait studio` ---------------------------------------------------------


def test_quadgait_studio_serves_the_page_and_ends_its_robot(tmp_path) -> None:
    """The README's main command, as a user runs it: a URL to open, and a clean stop."""
    import re
    import signal
    import socket
    import subprocess
    import sys
    import urllib.request

    # Port 0: the system picks free ports (a port probed free could be taken by a test that
    # runs beside this one before the studio binds it).
    command = [sys.executable, "-m", "quadgait", "studio", "--port", "0", "--robot-port", "0"]
    command += ["--gaits-dir", str(tmp_path)]
    studio = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        for line in studio.stdout:
            lines.append(line)
            if "open http://" in line:
                break
        url = line.split("open ", 1)[1].split()[0]
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+", url), "".join(lines)
        robot_port = int(
            next(text for text in lines if "robot listening" in text).rsplit(":", 1)[1]
        )
        with urllib.request.urlopen(url, timeout=60) as page:
            assert page.status == 200 and b"<html" in page.read(2000).lower()
        studio.send_signal(signal.SIGTERM)
        assert studio.wait(timeout=60) == 0
        with pytest.raises(OSError):  # the simulated robot it started is gone too
            socket.create_connection(("127.0.0.1", robot_port), timeout=2).close()
    finally:
        if studio.poll() is None:
            studio.kill()


def test_every_live_plot_line_is_a_column_the_live_data_gives(ers210) -> None:
    from quadgait.studio.live import PLOTS

    live = LiveData(ers210)
    for second in range(3):
        live.add(message(second * 0.5, xy=(0.05 * second, 0.0)))
    for _, _, lines, _ in PLOTS:
        columns = live.series(*(column for column, *_ in lines))
        assert len(columns) == len(lines) + 1 and all(len(c) == 3 for c in columns)


def test_the_sender_survives_a_value_json_cannot_carry() -> None:
    """NaN never reaches the robot, and the studio keeps sending what comes after it."""
    sent, notes = [], []

    class Client:
        def set_gait(self, **changes):
            import json

            json.dumps(changes, allow_nan=False)  # as RobotClient.request does
            sent.append(changes)
            return {"gait": {}}

        def set_command(self, *command):
            sent.append(command)

    page = SimpleNamespace(outbox=Outbox(), client=Client(), _closing=threading.Event())
    page._send_gait = lambda changes: page.client.set_gait(**changes)
    page._act = lambda kind, argument: None
    page._lost = lambda reason: notes.append(reason)
    page.on_notice = lambda title, body, *_: notes.append(title)
    thread = threading.Thread(target=Session._send_loop, args=(page,), daemon=True)
    thread.start()
    page.outbox.put(gait={"power_ratio": float("nan")})
    _within_a_minute(lambda: notes)  # the sender has dealt with it
    page.outbox.put(command=(0.1, 0.0, 0.0))
    _within_a_minute(lambda: sent)
    page._closing.set()
    thread.join(60)
    assert notes == ["Not sent"]
    assert sent == [(0.1, 0.0, 0.0)]


def _within_a_minute(check) -> None:
    """Wait until `check()` is true: a liveness deadline, not a speed target."""
    deadline = time.monotonic() + 60
    while not check():
        assert time.monotonic() < deadline, "not within 60 s"
        time.sleep(0.01)


@pytest.mark.skipif(sys.platform != "linux", reason="the parent-death signal is Linux's")
def test_the_simulated_robot_ends_when_the_studio_is_killed(tmp_path) -> None:
    import subprocess

    script = (
        "import os, signal\n"
        "from quadgait.studio.launch import SimulatedRobot\n"
        f"robot = SimulatedRobot(port=0, gaits_dir={str(tmp_path)!r})\n"
        "print(robot.process.pid, flush=True)\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    parent = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60
    )
    robot = Path(f"/proc/{int(parent.stdout.split()[0])}")

    def alive() -> bool:  # a zombie waiting for its (dead) parent's reaper counts as ended
        try:
            return "State:\tZ" not in (robot / "status").read_text()
        except FileNotFoundError:
            return False

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and alive():
        time.sleep(0.1)
    assert not alive(), "the robot outlived the studio that started it"
