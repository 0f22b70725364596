"""The studio in a real browser: Debian's Chromium, headless, driven by Playwright.

Each test works the page as a person would (slider keys, dropdowns, typing, hotkeys) and then
asks the robot itself, over the protocol, whether the change arrived. Screenshots go to
`test-artifacts/` (or $QUADGAIT_ARTIFACTS) for a person to look at.
"""

from __future__ import annotations

import pytest

from quadgait.studio.keys import KEY_SPEEDS
from quadgait.studio.launch import SimulatedRobot
from studio_browser import (  # noqa: F401 - pytestmark: skipped without Chromium
    CONNECTED,
    LIGHT,
    PAGE_TIMEOUT,
    Running,
    eventually,
    open_studio,
    pytestmark,
    robot_pixels,
    screenshot,
    sent,
    slider_row,
)


def test_the_page_loads_and_shows_the_walking_robot(page, running):
    page.get_by_text(CONNECTED).first.wait_for()
    try:
        eventually(lambda: robot_pixels(page.screenshot()) > 400, 60, "the robot in the view")
    finally:
        screenshot(page, "loaded")


def test_moving_the_beta_slider_changes_the_robots_gait(page, running):
    assert running.gait()["power_ratio"] == pytest.approx(0.4)
    thumb = slider_row(page, "β power ratio").get_by_role("slider")
    thumb.focus()
    for _ in range(5):
        thumb.press("ArrowRight")  # one step of 0.01 each
    eventually(
        lambda: running.gait()["power_ratio"] == pytest.approx(0.45),
        what="β = 0.45 on the robot",
    )
    assert thumb.get_attribute("aria-valuenow") == "0.45"
    # Arrows on a slider step the slider; they do not drive the robot.
    assert running.client.get_state()["command"] == [0.0, 0.0, 0.0]
    screenshot(page, "beta")


def test_choosing_the_pace_preset_changes_alpha_and_phi(page, running):
    page.get_by_role("combobox", name="gait", exact=True).click()
    page.get_by_role("option", name="pace", exact=True).click()
    eventually(lambda: running.gait()["name"] == "pace", what="the robot walks the pace")
    gait = running.gait()
    assert (gait["left_right_phase"], gait["diagonal_phase"]) == (0.5, 0.5)
    # The page shows the robot's new values.
    phi = slider_row(page, "φ diagonal phase").get_by_role("slider")
    eventually(lambda: phi.get_attribute("aria-valuenow") == "0.5", what="φ slider at 0.5")
    screenshot(page, "pace")


def test_a_rejected_value_shows_the_robots_reason_and_the_gait_stays(page, running):
    # FH = 150 mm is inside the ERS-210's range, but its legs cannot reach the floor from there.
    box = slider_row(page, "FH front height mm").locator("input.mantine-NumberInput-input")
    box.fill("150")
    box.press("Enter")
    page.get_by_text("out of reach", exact=False).first.wait_for(timeout=PAGE_TIMEOUT)
    assert page.get_by_text("Rejected:", exact=False).first.is_visible()
    assert running.gait()["front_height"] == pytest.approx(0.11)
    # The slider goes back to what the robot really has.
    thumb = slider_row(page, "FH front height mm").get_by_role("slider")
    eventually(lambda: thumb.get_attribute("aria-valuenow") == "110", what="FH back to 110")
    screenshot(page, "rejected")


def test_keys_drive_the_robot_while_held(page, running):
    """As in teleoperation tools and games: a key held walks, let go stops that axis."""

    def robot_has(vx: float, vy: float, wz: float, what: str) -> None:
        eventually(
            lambda: running.client.get_state()["command"] == pytest.approx([vx, vy, wz]),
            what=f"{what}: ({vx}, {vy}, {wz}) on the robot",
            show=lambda: (
                f"robot {running.client.get_state()['command']}, "
                f"studio {running.studio.session.command}"
            ),
        )

    speed, sideways, turn = KEY_SPEEDS["vx"], KEY_SPEEDS["vy"], KEY_SPEEDS["wz"]
    page.mouse.click(800, 700)  # on the 3D view, away from the panels
    page.keyboard.down("w")
    page.keyboard.down("q")
    robot_has(speed, 0.0, turn, "W and Q held")
    for _ in range(5):
        page.keyboard.down("w")  # the key's auto-repeat: still one press
    page.wait_for_timeout(1000)
    robot_has(speed, 0.0, turn, "W and Q still held, a second on")
    page.keyboard.up("w")
    robot_has(0.0, 0.0, turn, "W let go, Q held")
    page.keyboard.down("Shift")
    page.keyboard.down("ArrowLeft")
    robot_has(0.0, sideways, turn, "Shift+← held too")
    page.keyboard.up("ArrowLeft")
    page.keyboard.up("Shift")
    robot_has(0.0, 0.0, turn, "← let go")
    page.keyboard.up("q")
    robot_has(0.0, 0.0, 0.0, "all let go")
    # Space stops, even with a key held; the key let go later changes nothing.
    page.keyboard.down("s")
    robot_has(-speed, 0.0, 0.0, "S held")
    page.keyboard.press(" ")
    robot_has(0.0, 0.0, 0.0, "space stops the robot")
    page.keyboard.up("s")
    page.wait_for_timeout(500)
    robot_has(0.0, 0.0, 0.0, "S let go after space")
    # The page losing focus never hears a key come up: it lets go of them all.
    page.keyboard.down("d")
    robot_has(0.0, -sideways, 0.0, "D held")
    page.evaluate("window.dispatchEvent(new Event('blur'))")
    robot_has(0.0, 0.0, 0.0, "the page lost focus")
    page.keyboard.up("d")


def test_the_page_says_when_the_robot_goes_away_and_when_it_is_back(browser, tmp_path):
    setup = Running(tmp_path)
    again = None
    try:
        page = open_studio(browser, setup.studio)
        setup.robot.close()  # the robot process ends
        page.get_by_text("Robot disconnected").first.wait_for(timeout=PAGE_TIMEOUT)
        page.get_by_text("disconnected — reconnecting", exact=False).first.wait_for()
        screenshot(page, "disconnected")
        # A robot on the same port again: the studio finds it by itself.
        again = SimulatedRobot(port=setup.robot.port, gaits_dir=str(tmp_path))
        page.get_by_text("Robot connected").first.wait_for(timeout=PAGE_TIMEOUT)
        assert setup.studio.session.connected
        page.close()
    finally:
        setup.client.close()
        setup.studio.close()
        if again is not None:
            again.close()


def test_a_fall_is_shown_and_reset_stands_the_robot_up(page, running):
    # From the default gait, standing: the tests before may leave the pace walking (it sways
    # and may really fall, and a fallen robot gets up before it takes a command).
    running.client.load_gait("ers210-trot")
    running.client.reset()
    running.client.set_command(vx=0.1)
    eventually(lambda: running.client.get_state()["odometry"][0] > 0.02, what="walked 2 cm")
    # Stopped, so that the odometry stays where it is until the reset: the reset keeps the
    # command, and a robot walking on at 0.1 m/s leaves 2 cm of the origin in 0.2 s, sooner than
    # a loaded machine's polls may see it (a fresh clone missed it so).
    running.client.stop()
    # A real fall is hard to cause on purpose; the page is told of one as telemetry says it.
    state = {**running.studio.session.state, "fallen": True}
    running.studio.session._on_telemetry(state)
    page.get_by_text("The robot fell").first.wait_for(timeout=PAGE_TIMEOUT)
    page.get_by_role("tab", name="Drive").click()
    page.get_by_role("button", name="Reset after a fall").click()
    # The robot itself was reset: back at the origin of its odometry.
    eventually(lambda: abs(running.client.get_state()["odometry"][0]) < 0.02, what="odometry reset")
    eventually(lambda: running.studio.session.fallen is False, what="the studio knows")
    screenshot(page, "reset")


def test_the_kinematic_preview_draws_the_engine_without_physics(page, running):
    page.get_by_role("tab", name="View").click()
    switch = page.get_by_role("checkbox", name="kinematic preview (no physics)")
    assert "kinematic preview" not in page.get_by_text("Sony AIBO ERS-210 at").inner_text()
    switch.click()
    page.get_by_text("Sony AIBO ERS-210 at").get_by_text("kinematic preview").wait_for()
    studio = running.studio
    eventually(lambda: studio.preview.walk is not None, what="preview running")
    torso = studio.scene.view._frames[0][1]
    # No physics: the torso rides exactly at the gait's body height (a simulated one bobs).
    height = studio.preview.walk.engine.body_height
    eventually(lambda: abs(torso.position[2] - height) < 1e-9, what="torso at the body height")
    screenshot(page, "preview")
    switch.click()
    eventually(lambda: studio.preview.walk is None, what="preview off")


def test_the_view_tabs_light_changes_how_the_robot_is_drawn_and_it_stays_in_view(page, running):
    """What a newcomer told "Software WebGL rendering detected" can change on the page."""
    lighting = running.studio.scene.lighting
    page.get_by_role("tab", name="View").click()
    light = page.get_by_role("combobox", name="light", exact=True)
    assert light.input_value() == LIGHT == lighting.kind  # as the shared studio started
    try:
        drawn = {}
        for kind in ("full", "plain"):
            light.click()
            page.get_by_role("option", name=kind, exact=True).click()
            eventually(lambda kind=kind: lighting.kind == kind, what=f"the {kind} light")
            eventually(lambda kind=kind: light.input_value() == kind, what=f"the page: {kind}")

            # With an environment map viser shows the view faded (opacity 0.05) from when the
            # map arrives until it is decoded, then fades it in over five frames: seconds in
            # software WebGL, and under load the map may arrive after the dropdown shows the
            # choice. So look, as a person would, until the robot is there in its colours.
            def in_its_colours(kind=kind) -> bool:
                drawn[kind] = robot_pixels(screenshot(page, f"light-{kind}"))
                return drawn[kind] > 400

            eventually(
                in_its_colours, 60, f"the robot in its colours in the {kind} light", lambda: drawn
            )
    finally:
        lighting.set(LIGHT)  # the module's other tests share this studio


def test_a_gait_saved_from_the_page_is_kept_on_the_robot(page, running):
    box = slider_row(page, "name").locator("input")
    box.fill("my-trot")
    sent(page)  # the name, before the click (see `sent`)
    page.get_by_role("button", name="Save on the robot").click()
    eventually(lambda: "my-trot" in running.client.list_gaits()["saved"], what="saved on the robot")
    gait = page.get_by_role("combobox", name="gait", exact=True)
    gait.click()
    page.get_by_role("option", name="my-trot", exact=True).wait_for()


def test_gait_files_download_and_upload_through_the_page(page, running, tmp_path):
    import yaml

    from quadgait import gait as gait_module

    with page.expect_download() as download:
        page.get_by_role("button", name="Download gait file").click()
    path = tmp_path / download.value.suggested_filename
    download.value.save_as(path)
    # The robot's gait, under the name in the page's name box.
    downloaded = gait_module.load(path)
    assert downloaded.name == path.stem
    assert downloaded == gait_module.parse(running.gait()).replace(name=path.stem)

    mine = gait_module.preset("pace").replace(name="my-pace", beta=0.55)
    upload = tmp_path / "my-pace.yaml"
    gait_module.save(mine, upload)
    page.locator('input[type="file"]').set_input_files(str(upload))
    eventually(lambda: running.gait()["name"] == "my-pace", what="the uploaded gait walks")
    assert running.gait()["power_ratio"] == 0.55

    broken = tmp_path / "broken.yaml"
    broken.write_text(yaml.safe_dump({"power_ratio": 3}))
    page.locator('input[type="file"]').set_input_files(str(broken))
    page.get_by_text("broken.yaml is not a gait file").first.wait_for(timeout=PAGE_TIMEOUT)
    assert running.gait()["name"] == "my-pace"  # still the last valid gait
