"""The motion being designed on the studio's 3D robot: paws dragged, a trajectory scrubbed."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest
import viser

from quadgait import motion, robots
from quadgait.studio.motions import MotionsTab
from quadgait.studio.scene import RobotView
from quadgait.studio.session import Outbox

ERS210 = robots.load("ers210")
SITTING = motion.key_angles(motion.resolve("sit", ERS210), ERS210)[-1]
STANDING = motion.key_angles(motion.resolve("stand", ERS210), ERS210)[-1]


class Page:
    """A viser server, the 3D robot, and a Motions tab drawing its draft there (no browser)."""

    def __init__(self, joints_now=lambda: STANDING, where=lambda: None) -> None:
        self.server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        self.view = RobotView(self.server, ERS210)
        self.notes: list[tuple] = []
        self.outbox = Outbox()
        self.tab = MotionsTab(
            self.server.gui,
            ERS210,
            ["sit"],
            self.outbox,
            joints_now=joints_now,
            notify=lambda *note: self.notes.append(note),
            scene=self.server.scene,
            draw=self.view.show,
            where=where,
        )

    def close(self) -> None:
        self.server.stop()


@pytest.fixture
def page():
    opened = Page()
    yield opened
    opened.close()


def set_sliders(tab: MotionsTab, angles) -> None:
    for slider, angle in zip(tab.joints, angles, strict=True):
        slider.value = round(float(np.degrees(angle)), 1)


def test_the_draft_stands_level_on_the_3d_robot_with_a_gizmo_on_each_paw(page):
    tab = page.tab
    set_sliders(tab, STANDING)
    tab.show_on_view(True)
    view = tab.view
    assert view.on and all(gizmo.visible for gizmo in view.gizmos)
    np.testing.assert_allclose(view.torso[3:], [1.0, 0.0, 0.0, 0.0])  # level, facing +x
    paws = page.view.paws(view.torso, view.angles)
    np.testing.assert_allclose([g.position for g in view.gizmos], paws, atol=1e-9)
    assert paws[:, 2].min() == pytest.approx(ERS210.paw_radius, abs=1e-9)  # on the floor
    tab.show_on_view(False)
    assert not view.on and not any(gizmo.visible for gizmo in view.gizmos)


def test_a_dragged_paw_poses_its_leg_on_the_sliders_and_the_others_stay(page):
    tab = page.tab
    set_sliders(tab, STANDING)
    tab.show_on_view(True)
    view = tab.view
    before = tab.slider_angles()
    target = view.gizmos[0].position + np.array([0.015, 0.0, 0.02])  # fl: forward and up
    view._dragged(0, SimpleNamespace(phase="end", target=SimpleNamespace(position=target)))
    after = tab.slider_angles()
    assert not page.notes
    np.testing.assert_array_equal(after[3:], before[3:])  # only the front left leg moved
    assert np.abs(after[:3] - before[:3]).max() > np.radians(2)
    # The sliders' angles (to their 0.1° rounding) put the paw where it was dragged.
    paw = page.view.paws(view.torso, after)[0]
    np.testing.assert_allclose(paw, target, atol=1.5e-3)
    np.testing.assert_allclose(view.gizmos[0].position, page.view.paws(view.torso, view.angles)[0])


def test_a_paw_dragged_out_of_reach_is_refused_said_and_put_back(page):
    tab = page.tab
    set_sliders(tab, STANDING)
    tab.show_on_view(True)
    view = tab.view
    before, paw = tab.slider_angles(), view.gizmos[2].position.copy()
    far = paw + np.array([0.0, 0.0, -0.3])  # 30 cm below the rear left paw: past the leg
    # During the drag it is silently not followed; where the drag ends, it is said.
    view._dragged(2, SimpleNamespace(phase="update", target=SimpleNamespace(position=far)))
    assert not page.notes
    view._dragged(2, SimpleNamespace(phase="end", target=SimpleNamespace(position=far)))
    ((title, body, colour),) = page.notes
    assert "rl paw cannot go there" in title and "out of the leg's reach" in body
    assert colour == "orange"
    np.testing.assert_array_equal(tab.slider_angles(), before)
    np.testing.assert_allclose(view.gizmos[2].position, paw, atol=1e-9)


def test_a_turned_robot_s_draft_faces_its_way_and_its_paws_drag_in_its_body_frame():
    quarter = np.array([0.3, -0.2, 0.1, np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    page = Page(where=lambda: quarter)
    try:
        tab = page.tab
        set_sliders(tab, STANDING)
        tab.show_on_view(True)
        view = tab.view
        np.testing.assert_allclose(view.torso[[0, 1]], [0.3, -0.2])
        np.testing.assert_allclose(view.torso[3:], quarter[3:], atol=1e-12)
        # The robot faces +y: its forward is the world's +y, so a paw dragged along +y moves
        # forward in its body frame and the front left leg swings forward.
        target = view.gizmos[0].position + np.array([0.0, 0.015, 0.0])
        assert view.move_paw(0, target)
        forward = motion.paw_in_body_frame(ERS210, tab.slider_angles())[0]
        standing = motion.paw_in_body_frame(ERS210, STANDING)[0]
        assert forward[0] - standing[0] == pytest.approx(0.015, abs=1.5e-3)
        assert forward[1] == pytest.approx(standing[1], abs=1.5e-3)
    finally:
        page.close()


def test_scrubbing_the_draft_shows_its_trajectory_as_the_robot_would_play_it(page):
    tab = page.tab
    set_sliders(tab, SITTING)
    tab.add_pose()
    set_sliders(tab, STANDING)
    tab.add_pose()
    planned = motion.plan(ERS210, tab.draft.motion("x", "minimum_jerk"), STANDING).trajectory
    for at in (0.0, 0.4, 1.3, planned.duration):
        tab.scrub(at)
        np.testing.assert_allclose(tab.view.angles, planned.at(at), atol=1e-9)
    assert tab.view.on  # scrubbing shows the draft
    assert tab.preview_time.max == pytest.approx(round(planned.duration, 2))
    assert page.outbox.take(timeout=0.05) is None  # nothing sent to the robot


def test_a_draft_played_on_the_3d_robot_goes_through_its_trajectory_without_the_robot(page):
    tab = page.tab
    set_sliders(tab, SITTING)
    tab.gap.value = 0.3
    tab.add_pose()
    drawn = []
    draw = tab.view._draw
    tab.view._draw = lambda torso, joints: drawn.append(joints.copy()) or draw(torso, joints)
    tab.play_on_view()  # from the robot's joints now (standing) to the sitting key pose
    view = tab.view
    deadline = time.monotonic() + 60.0  # 0.3 s of motion; a loaded machine is slow, not wrong
    while view.playing and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not view.playing
    planned = motion.plan(ERS210, tab.draft.motion("x", "minimum_jerk"), STANDING).trajectory
    # It went from the standing pose through poses between to the sitting one, at the end
    # as the plan has it (the key pose as a motion file holds it, to 1e-6 rad).
    np.testing.assert_allclose(drawn[-1], planned.at(planned.duration), atol=1e-12)
    np.testing.assert_allclose(drawn[-1], tab.draft.poses[-1][1], atol=1e-6)
    ends = (STANDING, drawn[-1])
    between = [j for j in drawn if not any(np.allclose(j, end, atol=1e-3) for end in ends)]
    assert between, "no pose between the start and the key pose was drawn"
    # The time slider went along, to the end.
    assert tab.preview_time.value == pytest.approx(round(planned.duration, 2))
    assert page.outbox.take(timeout=0.05) is None  # played on the 3D robot, not sent


def test_without_key_poses_scrubbing_says_what_to_do_and_shows_nothing(page):
    page.tab.scrub(0.5)
    assert not page.tab.view.on
    ((title, body, _colour, _seconds),) = page.notes
    assert "cannot be played" in title and "no key pose" in body
