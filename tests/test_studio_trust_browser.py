"""A studio you can trust at first sight (issue 11), in a real browser: Debian's Chromium.

Each test works the page as a newcomer does (clicks, typing, keys) and then asks the robot
itself, over the protocol, what it has: what the page shows must be what the robot has, a
refusal must speak the page's units and not outstay its change, the gait dropdown must offer
only what this robot can walk. Screenshots go to `test-artifacts/` for a person to look at.
"""

from __future__ import annotations

import time

import pytest

from studio_browser import (  # noqa: F401 - pytestmark: skipped without Chromium
    CONNECTED,
    PAGE_TIMEOUT,
    eventually,
    open_studio,
    pytestmark,
    row,
    screenshot,
    sent,
    shown,
)

DRIVE = {"vx": "vx forward m/s", "vy": "vy left m/s", "wz": "wz turn left rad/s"}


def number_box(page, label: str):
    return row(page, label).locator("input.mantine-NumberInput-input")


def type_into(page, label: str, text: str) -> None:
    """As a person types: click into the box, select what is there, type, Enter."""
    box = number_box(page, label)
    box.click()
    box.press("Control+a")
    box.press_sequentially(text, delay=30)
    box.press("Enter")
    sent(page)  # before the next click, which would otherwise replace the typed value


def command(running) -> list[float]:
    return running.client.get_state()["command"]


def test_the_status_block_tells_a_newcomer_how_to_drive(page, running):
    running.studio.session.driven = False  # as on a studio just started
    hint = page.get_by_text("click the 3D view and hold W", exact=False).first
    hint.wait_for(timeout=PAGE_TIMEOUT)
    assert "let go to stop" in hint.inner_text()
    screenshot(page, "trust-hint")
    page.mouse.click(800, 700)  # on the 3D view, away from the panels
    page.keyboard.down("w")
    eventually(lambda: command(running)[0] > 0, what="W held drives the robot")
    hint.wait_for(state="hidden", timeout=PAGE_TIMEOUT)
    page.keyboard.up("w")
    eventually(lambda: command(running) == [0.0, 0.0, 0.0], what="W let go stops it")


def test_typed_drive_values_reach_the_robot_after_stop(page, running):
    """Stop, wait, type vx then wz: the robot has both, and the boxes show them (10 tries)."""
    running.studio.drive(0.0, 0.0, 0.0)
    page.get_by_role("tab", name="Drive").click()
    stop = page.get_by_role("button", name="Stop walking")
    for attempt in range(10):
        vx, wz = round(0.1 + 0.01 * attempt, 2), round(0.5 + 0.05 * attempt, 2)
        stop.click()  # the page sets the boxes back to 0 (they were not, after the first try)
        eventually(lambda: command(running) == [0.0, 0.0, 0.0], what="Stop stops the robot")
        time.sleep(2.0 if attempt % 2 else 0.5)
        type_into(page, DRIVE["vx"], f"{vx:g}")
        type_into(page, DRIVE["wz"], f"{wz:g}")
        eventually(
            lambda vx=vx, wz=wz: command(running) == pytest.approx([vx, 0.0, wz]),
            what=f"try {attempt}: vx {vx} and wz {wz} on the robot",
            show=lambda: f"robot {command(running)}, studio {running.studio.session.command}",
        )
        assert number_box(page, DRIVE["vx"]).input_value() == f"{vx:g}"
        assert number_box(page, DRIVE["wz"]).input_value() == f"{wz:g}"
    stop.click()
    screenshot(page, "trust-drive-typed")


def test_the_page_shows_what_the_robot_has_for_beta_and_vy(page, running):
    type_into(page, "β power ratio", "0.99")
    eventually(lambda: running.gait()["power_ratio"] == pytest.approx(0.99), what="β 0.99")
    thumb = row(page, "β power ratio").get_by_role("slider")
    eventually(lambda: thumb.get_attribute("aria-valuenow") == "0.99", what="β slider at 0.99")
    assert number_box(page, "β power ratio").input_value() == "0.99"

    running.studio.drive(0.0, 0.0, 0.0)
    page.get_by_role("tab", name="Drive").click()
    type_into(page, DRIVE["vy"], "0.5")  # beyond the slider's ±0.3 m/s
    page.get_by_text("is beyond the Drive range", exact=False).first.wait_for(timeout=PAGE_TIMEOUT)
    eventually(lambda: command(running)[1] == pytest.approx(0.3), what="vy 0.3 on the robot")
    vy = row(page, DRIVE["vy"]).get_by_role("slider")
    eventually(lambda: vy.get_attribute("aria-valuenow") == "0.3", what="vy slider at 0.3")
    eventually(lambda: number_box(page, DRIVE["vy"]).input_value() == "0.3", what="vy box 0.3")
    screenshot(page, "trust-beta-vy")
    page.get_by_role("button", name="Stop walking").click()


def test_the_gait_dropdown_offers_only_gaits_this_robot_can_walk(page, running):
    listing = running.client.list_gaits()["gaits"]
    unwalkable = {entry["name"] for entry in listing if not entry["walkable"]}
    assert {"go1-trot", "bound"} <= unwalkable  # the robot's own verdict, for the ERS-210
    page.get_by_role("combobox", name="gait", exact=True).click()
    page.get_by_role("option", name="trot", exact=True).wait_for()
    offered = set(page.get_by_role("option").all_inner_texts())
    assert offered and not offered & unwalkable, offered & unwalkable
    page.keyboard.press("Escape")
    note = page.get_by_text("not for this robot (", exact=False).first
    # Closed, the note is one line: no empty box under it before the next control.
    below = page.get_by_text("stroke shape", exact=True).first.bounding_box()
    assert below["y"] - (note.bounding_box()["y"] + note.bounding_box()["height"]) < 20
    assert not page.get_by_text("front_height (FH) = 300 mm", exact=False).first.is_visible()
    note.click()  # the closed note opens
    page.get_by_text("go1-trot", exact=True).first.wait_for(timeout=PAGE_TIMEOUT)
    page.get_by_text("front_height (FH) = 300 mm", exact=False).first.wait_for()  # mm, not m
    page.wait_for_timeout(500)  # the folder's opening
    screenshot(page, "trust-gaits")


def test_a_refusal_speaks_mm_clears_when_a_change_passes_and_no_new_page_sees_it(
    page, running, browser
):
    studio = running.studio

    def sides() -> str:
        return (
            f"robot front_height {running.gait()['front_height']}, page box "
            f"{number_box(page, 'FH front height mm').input_value()!r}, studio refusal "
            f"{studio.session.refusal}, message {studio.message.content!r}"
        )

    type_into(page, "FH front height mm", "150")  # in range, but the legs cannot reach from there
    shown(page, "Rejected: FH front height 150 mm", "the first refusal", sides)
    assert running.gait()["front_height"] == pytest.approx(0.11)
    # The notification gives the robot's reason once, in mm.
    notice = page.locator(".mantine-Notification-root", has_text="FH front height 150 mm")
    notice.first.wait_for()
    said = notice.first.inner_text()
    assert said.startswith("The robot refused the change"), said
    assert said.count("out of reach") == 1 and "The robot said" not in said, said
    screenshot(page, "trust-refusal")
    newcomer = open_studio(browser, running.studio)
    try:
        newcomer.get_by_text(CONNECTED).first.wait_for()
        # The page's controls are shared by every page: viser sends a new page their state,
        # then tells the studio, which clears the old refusal at once (a moment later).
        refusal = newcomer.get_by_text("Rejected:", exact=False).first
        refusal.wait_for(state="hidden", timeout=PAGE_TIMEOUT)
    finally:
        newcomer.close()
    type_into(page, "FH front height mm", "150")  # refused again
    page.get_by_text("Rejected:", exact=False).first.wait_for(timeout=PAGE_TIMEOUT)
    type_into(page, "β power ratio", "0.45")  # a change the robot accepts
    eventually(lambda: running.gait()["power_ratio"] == pytest.approx(0.45), what="β 0.45")
    page.get_by_text("Rejected:", exact=False).first.wait_for(state="hidden", timeout=PAGE_TIMEOUT)


def test_a_value_typed_at_a_persons_pace_is_answered_once_whole(page, running):
    """viser's number box sends each keystroke (1, 15, 150): the robot refuses FH 1 mm at once,
    and the page must not set the box back under the typing (it had: 150 typed became 1519)."""
    box = number_box(page, "FH front height mm")
    box.click()
    box.press("Control+a")
    box.press_sequentially("150", delay=250)  # a key every 0.25 s, as a person types
    assert box.input_value() == "150"  # what was typed, whole
    box.press("Enter")
    shown(page, "Rejected: FH front height 150 mm", "the refusal of 150 mm")
    eventually(lambda: box.input_value() == "110", what="FH back to the robot's 110 mm")
    notices = page.locator(".mantine-Notification-root", has_text="FH front height")
    assert notices.all_inner_texts() and all("150 mm" in n for n in notices.all_inner_texts()), (
        notices.all_inner_texts()  # no notification for the first digits
    )
    assert running.gait()["front_height"] == pytest.approx(0.11)


def test_a_changed_gait_says_modified_until_one_is_loaded(page, running):
    status = page.get_by_text("Sony AIBO ERS-210 at", exact=False).first
    status.wait_for()
    assert "(modified)" not in status.inner_text()
    type_into(page, "β power ratio", "0.5")
    eventually(lambda: "trot (modified)" in status.inner_text(), what="trot (modified)")
    screenshot(page, "trust-modified")
    page.get_by_role("combobox", name="gait", exact=True).click()
    page.get_by_role("option", name="pace", exact=True).click()
    eventually(lambda: running.gait()["name"] == "pace", what="the robot walks the pace")
    eventually(lambda: "(modified)" not in status.inner_text(), what="pace, as loaded")


CUT_NUMBERS = """() => {
  const measure = document.createElement("canvas").getContext("2d");
  return [...document.querySelectorAll("input.mantine-NumberInput-input")]
    .filter((box) => box.offsetParent !== null)  // those on the open tab
    .map((box) => {
      const style = getComputedStyle(box);
      measure.font = style.font;
      const room = box.clientWidth - parseFloat(style.paddingLeft);  // the text starts there
      return [box.value, measure.measureText(box.value).width, room];
    })
    .filter(([, width, room]) => width > room);
}"""
"""The number boxes whose value runs past the box's right edge: [value, text px, room px]."""


def _frame_edges_seen(page) -> list[float]:
    """For each figure on the open tab, how dark the middle of its frame's right edge is on
    screen (255: white, the figure drawn over its frame; the frame is grey)."""
    import io

    from matplotlib import image

    boxes = page.evaluate(
        """() => [...document.querySelectorAll(".js-plotly-plot")]
          .filter((plot) => plot.offsetParent !== null)
          .map((plot) => plot.parentElement.getBoundingClientRect().toJSON())"""
    )
    pixels = image.imread(io.BytesIO(page.screenshot()), format="png")[..., :3] * 255
    return [
        float(pixels[int(box["y"] + box["height"] / 2), int(box["right"] - 0.5)].mean())
        for box in boxes
    ]


def test_values_figures_and_plot_labels_are_shown_whole_at_both_window_sizes(page, running):
    """A tuned trot has five decimals (period 0.20357 s): every box shows its value whole,
    every figure its frame, every live plot room above for its top label."""
    running.client.load_gait("ers210-trot")
    running.client.set_gait(period=0.20357, swing_rise=0.28415, front_height=0.13403)
    period = number_box(page, "period s")
    eventually(lambda: period.input_value() == "0.204", 15, "period shown to 1 ms")
    for width, height in ((1600, 1000), (1280, 720)):
        page.set_viewport_size({"width": width, "height": height})
        page.get_by_role("tab", name="Gait").click()
        page.wait_for_timeout(500)
        # Each check waits for the page to settle (a loaded machine lays it out later).
        eventually(
            lambda: page.evaluate(CUT_NUMBERS) == [],
            what=f"{width}×{height}: values whole",
            show=lambda: page.evaluate(CUT_NUMBERS),
        )
        page.get_by_role("tab", name="Figures").click()
        page.wait_for_timeout(1000)

        def frames_whole() -> bool:
            edges = _frame_edges_seen(page)
            return len(edges) == 2 and max(edges) < 245

        eventually(
            frames_whole,
            what=f"{width}×{height}: frames whole",
            show=lambda: _frame_edges_seen(page),
        )
        screenshot(page, f"trust-whole-{width}")
        page.get_by_role("tab", name="Live").click()
        page.get_by_text("body roll and pitch, degrees").wait_for()
        page.wait_for_timeout(1000)

        # uPlot centres a y label on its tick: one at the top of the scale needs half its
        # height (6 px) above the plot area.
        def plot_tops() -> list[int]:
            return page.evaluate(
                """() => [...document.querySelectorAll(".uplot .u-over")]
                  .filter((over) => over.offsetParent !== null).map((over) => over.offsetTop)"""
            )

        eventually(
            lambda: len(tops := plot_tops()) == 4 and min(tops) >= 6,
            what=f"{width}×{height}: room above each plot's top label",
            show=plot_tops,
        )
        screenshot(page, f"trust-live-{width}")
    page.get_by_role("tab", name="Figures").click()
