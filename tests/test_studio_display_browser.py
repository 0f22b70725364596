"""What the studio shows, seen in a real browser (Debian's Chromium, headless, via Playwright).

The live charts after tab switches, the 3D view between the panels at two window sizes, the
floor under a walking robot, the figures' fixed axes, the page's title and the loading note.
Each test looks at the page (pixels of a screenshot, sizes of its elements, uPlot's own scales)
rather than only asking whether a control exists. Screenshots go to `test-artifacts/`.
"""

from __future__ import annotations

import io

import numpy as np

from quadgait.studio.live import PLOTS
from studio_browser import CHROMIUM, eventually, open_studio, pytestmark, screenshot  # noqa: F401 - pytestmark skips

CHART_STATE = """() => Object.values((window.__viserTestpoints || {}).uplots || {})
    .map(({chart}) => ({
        shown: chart.root.getBoundingClientRect().width > 0,
        min: chart.scales.x.min, max: chart.scales.x.max,
        first: chart.data[0][0], last: chart.data[0][chart.data[0].length - 1],
    }))"""
"""uPlot's x scale and the time span of the data each chart holds (viser's test hook)."""


def _pixels(png: bytes) -> np.ndarray:
    from matplotlib import image

    return (image.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)


def _coloured(png: bytes) -> int:
    """Pixels of a strong colour (the plotted lines; the grid, axes and text are grey)."""
    pixels = _pixels(png)
    return int((pixels.max(axis=-1) - pixels.min(axis=-1) > 60).sum())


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
    for index in range(len(PLOTS)):
        chart = charts.nth(index)
        chart.scroll_into_view_if_needed()
        assert _coloured(chart.screenshot()) > 400, f"chart {index} draws its lines"
