"""What did the run look like? Offscreen rendering of a recorded run, and a kinematic preview.

`render` replays a `Recording` (torso pose and joint positions at every motion frame) through
`mj_forward` — the recorded states exactly, no physics — and draws it with MuJoCo's offscreen
renderer and a camera that follows the torso. Output by the path's suffix: `.mp4` (needs the
`imageio-ffmpeg` package: `pip install imageio-ffmpeg`), `.gif`, or a folder of PNG frames.

Offscreen rendering needs OpenGL without a screen: set `MUJOCO_GL=egl` (Debian: libegl1 and
libgl1-mesa-dri) or `MUJOCO_GL=osmesa` (libosmesa6); `quadgait.sim` sets EGL when
MUJOCO_GL is unset.

`KinematicWalk` (and `preview`, a whole run of it) is the kinematic preview: the motion
engine's targets with the torso carried along the commanded path (dead reckoning of the walk
command at the gait's body height and pitch), no physics at all.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from quadgait.gait import Gait
from quadgait.preview import KinematicWalk
from quadgait.robots import Robot
from quadgait.sim.recording import Recording

FRAME_RATE = 25
"""Video frames per second."""


def preview(
    robot: Robot, gait: Gait, command: np.ndarray | tuple, seconds: float = 3.0
) -> Recording:
    """A run without physics: joints at the engine's targets, torso on the commanded path."""
    walk = KinematicWalk(robot, gait)
    frames = round(seconds / walk.engine.frame)
    torso = np.empty((frames + 1, 7))
    joints = np.empty((frames + 1, 12))
    for index in range(frames + 1):
        if index:
            walk.step(command)
        torso[index], joints[index] = walk.pose()
    time = np.arange(frames + 1) * walk.engine.frame
    return Recording(time, torso, joints, joints.copy())


def render(
    robot: Robot,
    recording: Recording,
    path: str | os.PathLike[str],
    width: int = 640,
    height: int = 480,
) -> int:
    """Draw a recording to a video or frames; returns the number of images written."""
    import mujoco

    from quadgait.sim.model import compile_model

    path = Path(path)
    writer = _writer(path)
    model = compile_model(robot)
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body("torso").id
    camera.distance = 6 * max(robot.body.size)
    camera.elevation = -20
    camera.azimuth = 135
    step = max(1, round(1 / (FRAME_RATE * (recording.time[1] - recording.time[0]))))
    images = 0
    with mujoco.Renderer(model, height, width) as renderer:
        for index in range(0, len(recording.time), step):
            data.qpos[:7] = recording.torso[index]
            data.qpos[7:] = recording.joints[index]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            writer.add(renderer.render())
            images += 1
    writer.close()
    return images


class _Frames:
    """PNG frames into a folder."""

    def __init__(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.folder, self.count = folder, 0

    def add(self, image: np.ndarray) -> None:
        from PIL import Image

        Image.fromarray(image).save(self.folder / f"frame{self.count:05d}.png")
        self.count += 1

    def close(self) -> None:
        pass


class _Gif:
    def __init__(self, path: Path) -> None:
        self.path, self.images = path, []

    def add(self, image: np.ndarray) -> None:
        from PIL import Image

        self.images.append(Image.fromarray(image))

    def close(self) -> None:
        if not self.images:
            return
        temporary = self.path.with_name(f".{self.path.name}.partial.gif")
        self.images[0].save(
            temporary,
            save_all=True,
            append_images=self.images[1:],
            duration=round(1000 / FRAME_RATE),
            loop=0,
        )
        os.replace(temporary, self.path)


class _Mp4:
    def __init__(self, path: Path) -> None:
        try:
            import imageio_ffmpeg
        except ImportError:
            raise ValueError(
                f"{path}: writing .mp4 needs the imageio-ffmpeg package "
                "(pip install imageio-ffmpeg); or give a .gif file or a folder for PNG frames"
            ) from None
        self.path = path
        self.temporary = path.with_name(f".{path.name}.partial.mp4")
        self.module, self.writer = imageio_ffmpeg, None

    def add(self, image: np.ndarray) -> None:
        if self.writer is None:
            height, width = image.shape[:2]
            self.writer = self.module.write_frames(
                str(self.temporary), (width, height), fps=FRAME_RATE, macro_block_size=1
            )
            self.writer.send(None)
        self.writer.send(np.ascontiguousarray(image))

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            os.replace(self.temporary, self.path)


def _writer(path: Path):
    suffix = path.suffix.lower()
    if suffix == ".mp4":
        return _Mp4(path)
    if suffix == ".gif":
        return _Gif(path)
    if suffix == "":
        return _Frames(path)
    raise ValueError(f"{path}: video must be .mp4, .gif, or a folder (no suffix) for PNG frames")
