"""The studio's Motions tab in a real browser: play a shipped motion, design one and play it.

Each test works the page as a person would and then asks the robot, over the protocol, what its
joints did (issue 21 item 5).
"""

from __future__ import annotations

import math
import time

import numpy as np

from quadgait import robots
from studio_browser import (  # noqa: F401 - pytestmark: skipped without Chromium
    eventually,
    pytestmark,
    row,
    screenshot,
    sent,
)

ERS210 = robots.load("ers210")
KNEE = ERS210.joint_names.index("fl_knee")


def _motions_tab(page) -> None:
    page.get_by_role("tab", name="Motions").click()
    page.get_by_role("button", name="Play motion").wait_for()


def _type(page, label: str, text: str) -> None:
    """As a person types into a number box: click, select what is there, type, Enter."""
    box = row(page, label).locator("input.mantine-NumberInput-input")
    box.click()
    box.press("Control+a")
    box.press_sequentially(text, delay=30)
    box.press("Enter")
    sent(page)  # before the next click, which would otherwise replace the typed value


def _motion(running):
    return running.client.get_state()["motion"]


def test_a_shipped_motion_plays_from_the_page_and_stops(page, running):
    _motions_tab(page)
    page.get_by_role("combobox", name="motion", exact=True).click()
    page.get_by_role("option", name="sit", exact=True).click()
    page.get_by_role("button", name="Play motion").click()
    eventually(lambda: (_motion(running) or {}).get("name") == "sit", what="the robot sits")
    page.get_by_text("sit:").first.wait_for()  # the page says so, in its words
    screenshot(page, "motion-sit")
    page.get_by_role("button", name="Stop the motion").click()
    eventually(
        lambda: _motion(running) is None or _motion(running)["phase"] == "standing",
        what="the sit stopped: back to the gait's pose",
    )
    eventually(lambda: _motion(running) is None, what="walking again")
    page.get_by_text("no motion playing").wait_for()


def test_a_two_pose_motion_designed_on_the_page_plays_on_the_robot(page, running):
    running.client.stop()
    _motions_tab(page)
    page.get_by_text("Design a motion").click()
    page.get_by_role("button", name="Take the robot's pose").click()
    screenshot(page, "motion-editor")
    thumb = row(page, "fl_knee").get_by_role("slider")
    standing = math.radians(float(thumb.get_attribute("aria-valuenow")))
    eventually(
        lambda: abs(running.client.get_state()["joints"][KNEE] - standing) < math.radians(1),
        what="the slider shows the robot's knee",
    )
    poses = []
    for _ in range(2):  # each key pose bends the knee 10° more than the last
        thumb.focus()
        for _ in range(20):
            thumb.press("ArrowRight")  # 0.5° a step
        poses.append(math.radians(float(thumb.get_attribute("aria-valuenow"))))
        sent(page)  # the knee's last step, before the click (see `sent`)
        page.get_by_role("button", name="Add key pose").click()
        sent(page)  # the click, before the next step
    page.get_by_text("at 2.00 s: fl_knee +10°").wait_for()  # 1 s apart: the default
    assert abs(poses[1] - poses[0] - math.radians(10)) < 1e-9
    # The second key pose moved half a second later, its joints kept (the sliders show it).
    page.get_by_text("Change a key pose").click()
    _type(page, "key pose", "2")
    page.get_by_role("button", name="Show it on the sliders").click()
    _type(page, "its time s", "2.5")
    page.get_by_role("button", name="Set it to the sliders and this time").click()
    page.get_by_text("at 2.50 s: fl_knee +10°").wait_for()
    # On the 3D robot first, by kinematics: the page says what the view shows, and nothing
    # is sent to the robot.
    page.get_by_role("checkbox", name="Show on the 3D robot").check()
    page.get_by_text("the 3D view shows the motion being designed").first.wait_for()
    page.get_by_text("Preview on the 3D robot").click()
    page.get_by_role("button", name="Play on the 3D robot").click()
    time.sleep(3.0)  # the draft's 2.5 s, played on the page's robot
    screenshot(page, "motion-draft-on-the-3d-robot")
    assert running.client.get_state()["motion"] is None
    # The time slider scrubs it: its start (the robot's pose then), its end (the last key pose).
    view, last = running.studio.motions.view, running.studio.motions.draft.poses[-1][1]
    eventually(lambda: np.allclose(view.angles, last, atol=1e-5), what="played to the end")
    scrubber = row(page, "time s").get_by_role("slider")
    scrubber.focus()
    scrubber.press("Home")
    eventually(lambda: abs(view.angles[KNEE] - last[KNEE]) > math.radians(15), what="at 0 s")
    scrubber.press("End")
    eventually(lambda: np.allclose(view.angles, last, atol=1e-5), what="scrubbed to the end")
    assert running.client.get_state()["motion"] is None
    page.get_by_role("checkbox", name="Show on the 3D robot").uncheck()
    page.get_by_text("the 3D view shows the motion being designed").first.wait_for(state="hidden")
    page.get_by_role("button", name="Play this motion on the robot").click()
    path = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        state = running.client.get_state()
        motion = state["motion"] or {}
        path.append((motion.get("phase"), state["targets"][KNEE], state["joints"][KNEE]))
        if motion.get("name") == "my-motion" and motion.get("done"):
            break
        time.sleep(0.05)
    screenshot(page, "motion-designed")
    phases = [phase for phase, _, _ in path]
    assert "playing" in phases and phases[-1] == "holding", phases[-5:]
    targets = np.array([target for phase, target, _ in path if phase == "playing"])
    # The robot's knee target went through the first key pose on its way to the second ...
    assert np.min(np.abs(targets - poses[0])) < math.radians(1.5)
    assert np.all(np.diff(targets) >= -1e-6)  # bending on, never back
    # ... and holds the second, its knee there (the servo's error under load, a few degrees).
    assert abs(path[-1][1] - poses[1]) < 1e-5
    eventually(
        lambda: abs(running.client.get_state()["joints"][KNEE] - poses[1]) < math.radians(4),
        what="the knee at the last key pose",
    )
    page.get_by_text("my-motion").first.wait_for()
    # Any key pose can be deleted: the first goes, the second keeps its time.
    _type(page, "key pose", "1")
    page.get_by_role("button", name="Delete this key pose").click()
    page.get_by_text("at 2.50 s: from wherever the joints are").wait_for()
    running.client.set_command(0.0, 0.0, 0.0)
