"""Offscreen rendering of runs and the kinematic preview."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import gait, robots
from quadgait.engine import Engine
from quadgait.sim import render, run

ERS210 = robots.load("ers210")
TROT = gait.preset("trot")


def test_preview_puts_the_joints_at_the_engines_targets():
    recording = render.preview(ERS210, TROT, (0.05, 0.0, 0.0), seconds=0.5)
    engine = Engine(ERS210, TROT)
    expected = [engine.targets.copy()] + [engine.step((0.05, 0.0, 0.0)).copy() for _ in range(62)]
    np.testing.assert_allclose(recording.joints, np.array(expected))


def test_preview_carries_the_torso_along_the_commanded_path():
    recording = render.preview(ERS210, TROT, (0.05, 0.0, 0.5), seconds=1.0)
    travelled = np.hypot(*(recording.torso[-1, :2] - recording.torso[0, :2]))
    assert travelled == pytest.approx(0.05 * 1.0, rel=0.05)  # an arc of 0.05 m/s for 1 s
    w, z = recording.torso[-1, 3], recording.torso[-1, 6]
    assert 2 * np.arctan2(z, w) == pytest.approx(0.5, rel=0.02)  # yawed left by 0.5 rad


def test_render_writes_png_frames_and_a_gif(tmp_path):
    _, recording = run.walk(ERS210, TROT, (0.1, 0.0, 0.0), seconds=1.0, settle=0.2, record=True)
    frames = render.render(ERS210, recording, tmp_path / "frames", width=64, height=48)
    assert frames == 26  # 1 s at 25 frames per second, both ends included
    assert len(list((tmp_path / "frames").glob("frame*.png"))) == frames
    gif = tmp_path / "run.gif"
    render.render(ERS210, recording, gif, width=64, height=48)
    assert gif.read_bytes()[:6] == b"GIF89a"


def test_an_unknown_video_format_is_refused(tmp_path):
    recording = render.preview(ERS210, TROT, (0.0, 0.0, 0.0), seconds=0.1)
    with pytest.raises(ValueError, match=r"\.mp4, \.gif, or a folder"):
        render.render(ERS210, recording, tmp_path / "run.avi")
