"""The studio's recordings in a real browser: replay one (scrub, play, pause, step: `quadgait
replay`), and record one with the Record button.

A recording of a trot and then a pace (`replay_recording`) opened in Debian's Chromium: the
time slider moved by a click on its track to two moments, one in each gait, must move the
robot the studio draws to the recorded pose and show the gait in force on the controls; Play,
Pause and the one-frame buttons must move the time as they say. A screenshot per moment goes
to `test-artifacts/`.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import record
from quadgait.studio import Studio
from quadgait.studio.launch import SimulatedRobot
from quadgait.studio.replay import ReplaySession
from replay_recording import trot_then_pace
from studio_browser import (
    LIGHT,
    PAGE_TIMEOUT,
    eventually,
    free_port,
    open_studio,
    robot_pixels,
    screenshot,
    slider_row,
)


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "trot-then-pace.mcap"
    change = trot_then_pace(path)
    studio = Studio(port=free_port(), session=ReplaySession(record.read(path)), light=LIGHT)
    yield studio, change
    studio.close()


def _torso_drawn(studio: Studio) -> np.ndarray:
    """Where the studio last put the torso's scene node (m)."""
    view = studio.scene.view
    torso = view.model.body("torso").id
    frame = next(frame for body, frame in view._frames if body == torso)
    return np.asarray(frame.position)


def _scrub_to(page, share: float) -> None:
    """Click the time slider's track at `share` (0–1) of its length, as a person scrubs."""
    track = slider_row(page, "time s").locator(".mantine-Slider-root")
    box = track.bounding_box()
    page.mouse.click(box["x"] + share * box["width"], box["y"] + box["height"] / 2)


def test_scrubbing_a_recording_moves_the_robot_and_shows_the_gait_then(browser, replay):
    studio, change = replay
    session = studio.replay
    run = session.run
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.set_default_timeout(PAGE_TIMEOUT)
    try:
        page.goto(studio.url)
        page.get_by_text("A recording, read only", exact=False).first.wait_for()
        page.get_by_text("Replay of a recording").first.wait_for()
        phi = slider_row(page, "φ diagonal phase").locator(
            "[role=slider]"
        )  # disabled: no role query
        assert phi.get_attribute("aria-disabled") == "true"  # read only
        status = page.get_by_text("replayed from", exact=False).first
        poses, gaits = [], []
        for share, gait, diagonal in ((0.25, "trot", "0"), (0.8, "pace", "0.5")):
            _scrub_to(page, share)
            expected = share * session.end_time
            eventually(
                lambda expected=expected: abs(session.time - expected) < 0.1,
                10,
                f"the time near {expected:.2f} s",
                lambda: session.time,
            )
            assert (session.time < change) == (gait == "trot")  # each side of the change
            row = session.row()
            eventually(
                lambda row=row: np.allclose(_torso_drawn(studio), run.torso[row, :3], atol=1e-9),
                10,
                "the torso drawn where it was recorded",
            )
            np.testing.assert_allclose(studio.scene.view.data.qpos[7:], run.joints[row])
            eventually(
                lambda diagonal=diagonal: phi.get_attribute("aria-valuenow") == diagonal,
                10,
                f"φ {diagonal} on the controls ({gait})",
            )
            eventually(lambda gait=gait: status.inner_text().endswith(f"gait {gait}"), 10, gait)
            page.get_by_text(f"t = {session.time:.3f} s", exact=False).first.wait_for()
            gaits.append(session.gait.name)
            poses.append(_torso_drawn(studio).copy())
            page.mouse.move(800, 900)  # off the slider: its hint would cover the file's name
            eventually(lambda: robot_pixels(page.screenshot()) > 400, 60, "the robot in the view")
            screenshot(page, f"replay-{gait}")
        assert gaits == ["trot", "pace"]
        assert np.linalg.norm(poses[1][:2] - poses[0][:2]) > 0.02  # it walked in between

        # Play moves the time on, Pause holds it.
        _scrub_to(page, 0.05)
        eventually(lambda: session.time < 0.4, 10, "back near the start")
        page.get_by_role("combobox", name="speed").click()
        page.get_by_role("option", name="0.5×", exact=True).click()
        eventually(lambda: session.speed == 0.5, 10, "half speed")
        page.get_by_role("button", name="Play").click()
        eventually(lambda: session.playing and session.time > 0.6, 10, "playing")
        page.get_by_role("button", name="Pause").click()
        eventually(lambda: not session.playing, 10, "paused")
        held = session.time
        page.get_by_role("button", name="Play").wait_for()  # the page says so too
        page.get_by_text(f"t = {held:.3f} s", exact=False).first.wait_for()
        assert "paused" in page.get_by_text(f"t = {held:.3f} s", exact=False).first.inner_text()
        page.wait_for_timeout(500)
        assert session.time == held
        page.mouse.move(800, 900)
        screenshot(page, "replay-paused")
        # One frame forward, one back.
        row = session.row()
        page.get_by_role("button", name="forward ▶").click()
        eventually(lambda: session.row() == row + 1, 10, "one frame on")
        page.get_by_role("button", name="◀ back").click()
        eventually(lambda: session.row() == row, 10, "one frame back")
    finally:
        page.close()


def test_the_record_button_records_the_robot_and_says_so(browser, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the robot starts here, its recordings directory relative
    robot = SimulatedRobot(port=0, gaits_dir=str(tmp_path / "gaits"), recordings_dir="runs")
    studio = Studio("127.0.0.1", robot.port, port=free_port(), light=LIGHT)
    try:
        page = open_studio(browser, studio)
        page.get_by_role("tab", name="Drive").click()
        page.get_by_role("button", name="Record").click()
        stop_recording = page.get_by_role("button", name="Stop recording")
        stop_recording.wait_for(timeout=PAGE_TIMEOUT)
        # The file by its absolute path, wherever the studio was started.
        page.get_by_text(f"recording to {tmp_path / 'runs'}/run-", exact=False).first.wait_for()
        # Two stops, told apart: the walk's red, the recording's not.
        stop_walking = page.get_by_role("button", name="Stop walking")
        colours = [
            button.evaluate("(element) => getComputedStyle(element).backgroundColor")
            for button in (stop_walking, stop_recording)
        ]
        assert colours[0] != colours[1], colours
        eventually(lambda: studio.recording.status["frames"] > 100, 15, "frames recorded")
        screenshot(page, "recording")
        stop_recording.click()
        page.get_by_text("last recording", exact=False).first.wait_for(timeout=PAGE_TIMEOUT)
        files = list((tmp_path / "runs").glob("*.mcap"))
        assert len(files) == 1 and len(record.read(files[0])) > 100
        page.get_by_text(f"quadgait replay {files[0]}", exact=False).first.wait_for()
        screenshot(page, "recorded")
        page.close()
    finally:
        studio.close()
        robot.close()


def test_a_replay_of_a_changed_gait_says_modified(browser, tmp_path):
    from test_studio_replay import modified_recording

    path = tmp_path / "trot-then-pace.mcap"
    trot_then_pace(path)
    changed = modified_recording((path, None), tmp_path / "modified.mcap")
    studio = Studio(port=free_port(), session=ReplaySession(record.read(changed)), light=LIGHT)
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.set_default_timeout(PAGE_TIMEOUT)
    try:
        page.goto(studio.url)
        status = page.get_by_text("replayed from", exact=False).first
        eventually(lambda: "gait ers210-trot (modified)" in status.inner_text(), 30, "modified")
        page.get_by_text("ers210-trot (modified) since 0.00 s", exact=False).first.wait_for()
        screenshot(page, "replay-modified")
    finally:
        page.close()
        studio.close()
