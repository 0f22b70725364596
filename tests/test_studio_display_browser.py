"""What the studio shows, seen in a real browser (Debian's Chromium, headless, via Playwright).

The live charts after tab switches, the 3D view between the panels at two window sizes, the
floor under a walking robot, the figures' fixed axes, the page's title and the loading note.
Each test looks at the page (pixels of a screenshot, sizes of its elements, uPlot's own scales)
rather than only asking whether a control exists. Screenshots go to `test-artifacts/`.
"""

from __future__ import annotations

import io

import numpy as np
import pytest
import scipy.ndimage
from matplotlib import image

from quadgait.studio.live import PLOTS
from quadgait.studio.scene import TORSO_COLOUR, Floor
from studio_browser import (  # noqa: F401 - pytestmark: skipped without Chromium
    CHROMIUM,
    Running,
    eventually,
    open_studio,
    pytestmark,
    screenshot,
)

CHART_STATE = """() => Object.values((window.__viserTestpoints || {}).uplots || {})
    .map(({chart}) => ({
        shown: chart.root.getBoundingClientRect().width > 0,
        min: chart.scales.x.min, max: chart.scales.x.max,
        low: chart.scales.y.min, high: chart.scales.y.max,
        first: chart.data[0][0], last: chart.data[0][chart.data[0].length - 1],
    }))"""
"""uPlot's x and y scales and the time span of the data each chart holds (viser's test hook)."""


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    """This module judges the look: the studio as `quadgait studio` starts it (full light)."""
    setup = Running(tmp_path_factory.mktemp("robot-gaits"), light="full")
    yield setup
    setup.close()


def _pixels(png: bytes) -> np.ndarray:
    return (image.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)


def _coloured(png: bytes) -> int:
    """Pixels of a strong colour (the plotted lines; the grid, axes and text are grey)."""
    pixels = _pixels(png)
    return int((pixels.max(axis=-1) - pixels.min(axis=-1) > 60).sum())


PLOT_LEFTS = """() => [...document.querySelectorAll(".uplot-container .u-over")]
    .filter((over) => over.offsetParent !== null).map((over) => over.offsetLeft)"""
"""Each shown chart's plot area: its left edge in its canvas (the y axis lies left of it)."""


def _tick_labels(png: bytes, plot_left: int) -> int:
    """Dark grey pixels left of a chart's plot area: its y axis's tick labels."""
    pixels = _pixels(png)[:, : max(plot_left - 2, 0)]
    grey = pixels.max(axis=-1) - pixels.min(axis=-1) < 30
    return int((grey & (pixels.max(axis=-1) < 160)).sum())


def test_the_live_charts_draw_their_axes_the_first_time_they_are_shown(browser, running) -> None:
    # A newcomer's first look at the Live tab (Chromium without a GPU, the page given time to
    # load, as `look-at-studio` does): four charts drew their lines without grid or tick labels
    # in 4 of 5 pages, until a tab switch sized them again.
    without_gpu = browser.browser_type.launch(executable_path=str(CHROMIUM), args=["--disable-gpu"])
    try:
        page = open_studio(without_gpu, running.studio)
        page.wait_for_timeout(6000)
        page.get_by_role("tab", name="Live").click()
        charts = page.locator(".uplot-container canvas")
        eventually(lambda: len(page.evaluate(PLOT_LEFTS)) == len(PLOTS), what="the live charts")

        def labels() -> list[int]:
            lefts = page.evaluate(PLOT_LEFTS)
            return [_tick_labels(charts.nth(i).screenshot(), left) for i, left in enumerate(lefts)]

        eventually(lambda: min(labels()) > 50, 5, "every chart's tick labels", show=labels)
        screenshot(page, "live-first-shown")
    finally:
        without_gpu.close()


def test_the_live_charts_draw_the_last_seconds_after_switching_tabs(browser, running) -> None:
    # Chromium without a GPU, as a newcomer's look found it: slow enough that a chart rebuilt
    # at a tab switch takes new data before its first drawing (viser then kept a 0-1 s window).
    without_gpu = browser.browser_type.launch(executable_path=str(CHROMIUM), args=["--disable-gpu"])
    try:
        page = open_studio(without_gpu, running.studio)
        _switch_tabs_and_check_the_charts(page)
    finally:
        without_gpu.close()


def _switch_tabs_and_check_the_charts(page) -> None:
    page.get_by_role("tab", name="Live").click()
    for tab in ("Figures", "Live", "Figures", "Live"):
        page.get_by_role("tab", name=tab).click()
        page.wait_for_timeout(2000)  # several redraws, some while the charts are hidden
    charts = page.locator(".uplot-container canvas")
    eventually(lambda: charts.count() >= len(PLOTS), what="the live charts")

    def showing_the_data() -> bool:
        shown = [state for state in page.evaluate(CHART_STATE) if state["shown"]]
        return len(shown) == len(PLOTS) and all(
            state["last"] - state["first"] > 5  # some seconds of telemetry held...
            and state["min"] <= state["first"] + 1  # ...and in view, up to the newest sample
            and state["last"] <= state["max"] < state["last"] + 1
            for state in shown
        )

    eventually(
        showing_the_data,
        20,
        "every chart's time axis on its data",
        show=lambda: page.evaluate(CHART_STATE),
    )
    screenshot(page, "live-after-tab-switches")
    # The y scales: about zero and at least their least span (a robot at rest was drawn on 0 to
    # 100 m/s), not wider than a walk needs; the servo chart's fixed 0-110%.
    for state, (title, _, _, y_scale) in zip(page.evaluate(CHART_STATE), PLOTS, strict=True):
        if isinstance(y_scale, dict):
            assert [state["low"], state["high"]] == y_scale["range"], title
        else:
            assert state["low"] <= -y_scale and state["high"] >= y_scale, (title, state)
            assert state["high"] - state["low"] < 20 * y_scale, (title, state)
    for index in range(len(PLOTS)):
        chart = charts.nth(index)
        chart.scroll_into_view_if_needed()
        assert _coloured(chart.screenshot()) > 400, f"chart {index} draws its lines"


VIEW = """() => {
    const box = (element) => {
        const r = element.getBoundingClientRect();
        return [r.left, r.top, r.width, r.height];
    };
    const canvases = [...document.querySelectorAll("canvas")]
        .filter((c) => !c.closest(".uplot, .js-plotly-plot"))
        .sort((a, b) => b.width * b.height - a.width * a.height);
    const notes = [...document.querySelectorAll(".mantine-Notification-root")].map(box);
    return canvases.length ? {view: box(canvases[0]), notes} : null;
}"""
"""The 3D view's box on the page (its canvas) and the notifications' boxes over it."""


ON_TOP = """([x, y]) => {
    const element = document.elementFromPoint(x, y);
    const name = element.tagName.toLowerCase();
    return name === "canvas" ? name : `${name}: ${element.outerHTML.slice(0, 300)}`;
}"""
"""What the page has on top at a point: "canvas", or the element's tag and its start."""


ROBOT_SPAN = 20
"""The fewest pixels the robot's torso and head span, up and across, in either window size."""


def robot_in_view(page) -> tuple[int, str]:
    """The torso's pixels inside the 3D view (notes over it left out), and what the page has on
    top at their middle: "canvas" when nothing covers the robot."""
    boxes = page.evaluate(VIEW)
    if boxes is None:
        return 0, "no 3D view"
    pixels = _pixels(page.screenshot())
    mask = np.zeros(pixels.shape[:2], dtype=bool)
    left, top, width, height = (round(value) for value in boxes["view"])
    mask[top : top + height, left : left + width] = True
    for left, top, width, height in (map(round, note) for note in boxes["notes"]):
        mask[max(top, 0) : top + height, max(left, 0) : left + width] = False
    red, green, blue = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    assert TORSO_COLOUR[0] > TORSO_COLOUR[2]
    torso = mask & (red - blue > 50) & (red - green > 30) & (red > 120)
    if not torso.any():
        return 0, "no robot"
    # The torso and head: the largest patch of their colour. The view's box takes in the panels
    # floating over it, whose red bars and orange sliders have that colour too: a suite's run
    # found the middle of all such pixels on a panel, with the robot in plain view. And a
    # slider's bar (a few pixels high) is the largest patch in a frame drawn just after the
    # window's resize, before the 3D view has drawn the robot again (a fresh clone's run):
    # only a patch at least ROBOT_SPAN pixels both ways can be the robot.
    patches, count = scipy.ndimage.label(torso)
    sizes = np.bincount(patches.ravel(), minlength=count + 1)[1:]
    for index, (down, across) in enumerate(scipy.ndimage.find_objects(patches)):
        if down.stop - down.start < ROBOT_SPAN or across.stop - across.start < ROBOT_SPAN:
            sizes[index] = 0
    if not sizes.any():
        return 0, "no robot (only thin bars of its colour)"
    rows, columns = np.nonzero(patches == 1 + int(np.argmax(sizes)))
    on_top = page.evaluate(ON_TOP, [float(np.median(columns)), float(np.median(rows))])
    return len(rows), on_top


FIGURE_FIT = """() => [...document.querySelectorAll(".js-plotly-plot")]
    .filter((plot) => plot.getBoundingClientRect().width > 0)
    .map((plot) => {
        const inner = plot.getBoundingClientRect();
        const frame = plot.closest(".mantine-ScrollArea-viewport").getBoundingClientRect();
        const svg = plot.querySelector("svg.main-svg").getBoundingClientRect();
        const paper = plot.parentElement.getBoundingClientRect();
        return {
            title: plot._fullLayout.title.text,
            inside: inner.top >= frame.top && inner.bottom <= frame.bottom + 1
                && inner.left >= frame.left && inner.right <= frame.right + 1,
            clipped: svg.width > paper.width + 1 || svg.height > paper.height + 1,
        };
    })"""
"""Whether each figure shown lies wholly in its panel's visible part, and its drawing in its box."""


@pytest.mark.parametrize("size", [(1600, 1000), (1280, 720)])
def test_the_panels_leave_the_robot_in_view_and_the_step_figure_fits(page, running, size) -> None:
    width, height = size
    page.set_viewport_size({"width": width, "height": height})
    # A pointer left over the robot (an earlier test clicked the view) lights the hovered mesh
    # and puts viser's hover layer on top: that is no panel; move it onto the figure panel.
    page.mouse.move(5, height - 5)
    found = []
    eventually(
        lambda: found.append(robot_in_view(page)) or found[-1][0] > 400,
        60,
        f"the robot in the 3D view at {width}×{height}",
        show=lambda: found[-1],
    )
    screenshot(page, f"view-{width}x{height}")
    _, on_top = found[-1]
    assert on_top == "canvas", f"a panel covers the robot ({on_top} on top of it)"
    # The 3D view is the space between the two docked panels.
    view = page.evaluate(VIEW)["view"]
    assert view[2] >= 0.3 * width and view[0] > 300 and view[0] + view[2] < width - 300
    # The controls' tabs on one row: docked without a width, viser once gave the panel 324 px at
    # 1600×1000 and put the last tab on a row of its own.
    rows = {
        tab: round(page.get_by_role("tab", name=tab, exact=True).bounding_box()["y"])
        for tab in ("Gait", "Drive", "View", "Motions", "Servos")
    }
    assert len(set(rows.values())) == 1, f"the controls' tabs on several rows: {rows}"

    page.get_by_role("tab", name="Figures").click()
    eventually(
        lambda: any("max" in figure["title"] for figure in page.evaluate(FIGURE_FIT)),
        30,
        "the step figure",
    )
    # Once the panel has laid its figures out (later on a loaded machine), each fits.
    eventually(
        lambda: all(f["inside"] and not f["clipped"] for f in page.evaluate(FIGURE_FIT)),
        30,
        f"every figure inside its panel and its box at {width}×{height}",
        show=lambda: page.evaluate(FIGURE_FIT),
    )
    assert page.title() == f"quadgait studio — {running.studio.robot.title}"


STEP_FIGURE = """() => {
    const plot = [...document.querySelectorAll(".js-plotly-plot")]
        .find((p) => p._fullLayout.title.text.includes("step"));
    if (!plot) return null;
    const layout = plot._fullLayout, across = layout.xaxis, ahead = layout.yaxis;
    const strokes = plot._fullData.filter((trace) => trace.name === "command strokes")
        .map((trace) => Math.hypot((trace.x[1] - trace.x[0]) * across._m,
                                   (trace.y[1] - trace.y[0]) * ahead._m));
    return {title: layout.title.text, across: across.range, ahead: ahead.range,
            plot: [layout._size.w, layout._size.h], strokes};
}"""
"""The step figure as drawn: its title, axis ranges (mm), plot size and stroke lengths (px)."""


def _step_figure_drawn(page, title: str, strokes: int):
    """The step figure once its title says `title` and it draws `strokes` command strokes."""
    figure = page.evaluate(STEP_FIGURE)
    if figure is None or title not in figure["title"] or len(figure["strokes"]) != strokes:
        return None
    return figure


def test_the_step_figure_holds_its_axes_while_driving(page, running) -> None:
    page.get_by_role("tab", name="Figures").click()
    seen = []
    for vx, title in ((0.0, "maximum step"), (0.05, "scaled"), (0.15, "scaled"), (0.0, "maximum")):
        running.studio.drive(vx, 0.0, 0.0)
        strokes = 4 if vx else 0
        eventually(
            lambda t=title, n=strokes: _step_figure_drawn(page, t, n) is not None,
            30,
            f"the step figure at vx {vx}",
        )
        seen.append(_step_figure_drawn(page, title, strokes))
        if vx:
            # The command's strokes are marks one sees, not a few pixels.
            assert min(seen[-1]["strokes"]) > 8, seen[-1]["strokes"]
    screenshot(page, "step-figure-driving")
    for figure in seen[1:]:
        assert (figure["across"], figure["ahead"], figure["plot"]) == (
            seen[0]["across"],
            seen[0]["ahead"],
            seen[0]["plot"],
        )
    assert seen[0]["across"][0] > seen[0]["across"][1]  # y left is drawn to the left


def test_the_floor_stays_under_a_robot_that_walks_away(page, running) -> None:
    studio = running.studio
    # A pointer an earlier test left over the view would light the robot walking under it and
    # put viser's hover layer (a div) on top of it (a fresh-clone run saw that): move it off.
    page.mouse.move(5, page.viewport_size["height"] - 5)
    running.client.set_command(vx=0.2)
    try:
        eventually(lambda: running.client.get_state()["odometry"][0] > 0.4, 60, "walked 40 cm")

        def floor_under_the_robot() -> bool:  # as drawn: the studio draws a little behind
            torso = studio.scene.view._frames[0][1].position
            centre = np.array(studio.scene.floor.centre)
            return bool(
                np.linalg.norm(centre) >= Floor.SECTION  # the floor moved with the robot...
                and np.all(np.abs(np.array(torso[:2]) - centre) <= Floor.SECTION)  # ...under it
            )

        eventually(floor_under_the_robot, 30, "the floor moved with the robot, under it")
        # In view, nothing over it (a suite's run once saw a div on top of it for a moment,
        # the pointer away from the view: a passing overlay, not a panel, may go first).
        found = []
        eventually(
            lambda: (
                found.append(robot_in_view(page))
                or (found[-1][0] > 400 and found[-1][1] == "canvas")
            ),
            30,
            "the walking robot in the 3D view, nothing over it",
            show=lambda: found[-1],
        )
        assert found[-1][1] == "canvas"
    finally:
        running.client.stop()
        screenshot(page, "walked-away")


WATCH_NOTE = """
window.__loadingNote = {seen: false, gone: false};
new MutationObserver(() => {
    const note = window.__loadingNote;
    const shown = (document.body.innerText || "").includes("Loading the 3D robot");
    if (shown) note.seen = true;
    if (note.seen && !shown) note.gone = true;
}).observe(document, {childList: true, subtree: true, characterData: true});
"""
"""Records whether the page ever showed the loading note, and whether it went afterwards."""


def test_a_new_page_says_the_3d_robot_is_loading_until_it_is_drawn(browser, running) -> None:
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    try:
        page.add_init_script(WATCH_NOTE)
        page.goto(running.studio.url)
        eventually(lambda: page.evaluate("() => window.__loadingNote.seen"), 60, "the note")
        eventually(lambda: page.evaluate("() => window.__loadingNote.gone"), 120, "the note gone")
        # Gone because the 3D view drew the robot: it is there to be seen.
        found = []
        eventually(
            lambda: found.append(robot_in_view(page)) or found[-1][0] > 400,
            30,
            "the robot in the 3D view",
            show=lambda: found[-1],
        )
        assert not page.get_by_text("Loading the 3D robot").count()
        screenshot(page, "loaded-note-gone")
    finally:
        page.close()
