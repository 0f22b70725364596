"""`quadgait calibrate-servos --page` in Chromium: the guide a person follows in the browser,
on servos whose zeros and directions are wrong (test_servo_guide.py's)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadgait.calibrate_servos.page import GuidePage
from quadgait.hardware import ServoBackend
from quadgait.hardware.servo_guide import Guide, reference_pose
from studio_browser import (  # noqa: F401 - pytestmark: the skip mark
    PAGE_TIMEOUT,
    eventually,
    pytestmark,
    screenshot,
    slider_row,
)
from test_servo_guide import ROBOT, MiscalibratedServos


@pytest.fixture
def guided(tmp_path):
    true_direction = np.ones(12)
    true_direction[0] = -1.0  # fl_abductor mounted mirrored
    servos = MiscalibratedServos(np.zeros(12), true_direction, start=reference_pose(ROBOT))
    page = GuidePage(
        Guide(ROBOT, ServoBackend(ROBOT, servos, sleep=lambda _: None), tmp_path / "servos.json"),
        port=0,
    )
    page.start()
    yield page, servos
    page.close()


def test_a_person_calibrates_every_joint_from_the_page_and_saves(browser, guided):
    page_server, servos = guided
    size = (1280, 720)  # the smaller window: all of the panel must fit it
    page = browser.new_page(viewport={"width": size[0], "height": size[1]})
    page.set_default_timeout(PAGE_TIMEOUT)
    try:
        page.goto(page_server.url)
        page.get_by_text("Joint 1 of 12").wait_for()
        page.get_by_text("fl_abductor (abductor) at +0°").wait_for()
        page.get_by_text("a positive turn moves the fl paw outward").wait_for()

        page.get_by_role("button", name="+1", exact=True).click()
        page.get_by_text("fl_abductor moved +1° (+1.0° in all)").wait_for()
        assert servos.zero[0] == pytest.approx(np.radians(1.0))
        # The offset slider shows the joint's nudges in all, and typing into it nudges too.
        thumb = slider_row(page, "Offset (°)").get_by_role("slider")
        eventually(lambda: thumb.get_attribute("aria-valuenow") == "1", what="slider at 1°")
        box = slider_row(page, "Offset (°)").locator("input.mantine-NumberInput-input")
        box.fill("2.5")
        box.press("Enter")
        page.get_by_text("fl_abductor moved +1.5° (+2.5° in all)").wait_for()
        assert servos.zero[0] == pytest.approx(np.radians(2.5))
        # Saving before every joint is done is refused, and says what is left.
        page.get_by_role("button", name="Save and stand").click()
        page.get_by_text("12 joint(s) left to calibrate before saving").wait_for()
        page.get_by_role("button", name="Test move").click()
        page.get_by_text("tested").wait_for()
        page.get_by_role("button", name="the other way").click()
        page.get_by_text("direction reversed").wait_for()
        assert servos.direction[0] == -1.0
        screenshot(page, f"servo-guide-{size[0]}")
        for joint in range(2, 13):
            page.get_by_role("button", name="Next joint").click()
            page.get_by_text(f"Joint {joint} of 12").wait_for()
        page.get_by_text(f"{ROBOT.joint_names[-1]} (knee)").wait_for()
        page.get_by_role("button", name="Next joint").click()
        page.get_by_text("All twelve joints done").wait_for()
        page.get_by_role("button", name="Save and stand").click()
        page.get_by_text("paw heights").wait_for()
        written = json.loads(page_server.guide.path.read_text())
        assert written["direction"][0] == -1.0
        # The page shows the robot and the marker on the joint (the 3D view drew something).
        canvas = page.locator("canvas").first
        assert canvas.bounding_box()["width"] > size[0] / 2
    finally:
        page.close()
