"""What does the robot record while it walks? Its motion frames, to an MCAP file.

`RobotRecording` feeds each frame of the control loop to a `quadgait.record.Recorder`: in the
loop, one call that copies a dozen small arrays into the recorder's bounded buffer (tens of
µs); the encoding and the writing happen on the recorder's own thread. A full buffer drops
frames and counts them; a write that fails (a full disk) stops the recording, which telemetry
then reports, and the robot walks on. Gait changes are recorded with who made them.

Where recordings go when a client asks for one (`start_recording`): `RecordingShelf`, a
directory of the robot's, under names that are safe as file names.
"""

from __future__ import annotations

import datetime
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadgait import scheduling
from quadgait.gait import Gait
from quadgait.record import Recorder, RecordingError, channels

if TYPE_CHECKING:
    from quadgait.link.robot import Controller


class RobotRecording:
    """One recording of a running `Controller`, from `start` to `close`.

    `settings`: what a physics replay needs beyond the robot's name and frame (the simulated
    backend's `recording_settings()`: time step, floor friction, variation). Raises
    `RecordingError` at once for a path that cannot be written.
    """

    def __init__(
        self, path: str | os.PathLike[str], controller: Controller, settings: dict[str, Any]
    ) -> None:
        engine = controller.engine
        self.path = os.fspath(path)
        # Time 0 of the file is the frame the recording starts at; the robot's own clock
        # (engine.time) goes on in the `frame` channel's numbers.
        self._start = engine.time
        self.recorder = Recorder(
            self.path,
            controller.robot.joint_names,
            {"robot": controller.robot.name, "frame": engine.frame, **settings},
            paw_frame=channels.BODY,
            writer_setup=scheduling.background,  # below the loop, if that runs in real time
        )
        self.recorder.gait(0.0, engine.gait, "start")

    def frame(self, controller: Controller, targets, compute: float, late: bool) -> None:
        """Record the frame the controller has just run (`targets` the engine's, rad)."""
        engine, state = controller.engine, controller.state
        self.recorder.frame(
            engine.time - self._start,
            state.joints,
            targets,
            speeds=state.speeds,
            torques=state.torques,
            torso=state.torso,
            odometry=controller.odometry.pose,
            paws=engine.paws,  # the commanded paws, in the level body frame
            contacts=state.contacts,
            commanded=(controller.command.vx, controller.command.vy, controller.command.wz),
            applied=engine.command,
            scale=engine.scale,
            index=engine.frame_index,
            compute=compute,
            late=late,
            overruns=controller.timing.overruns,
            controls=state.controls,
        )

    def gait(self, controller: Controller, gait: Gait, source: str) -> None:
        """A gait change the next frame uses, and who made it."""
        self.recorder.gait(controller.engine.time - self._start, gait, source)

    def motion(
        self,
        controller: Controller,
        event: str,
        name: str,
        motion: dict[str, Any] | None,
        source: str,
    ) -> None:
        """A fixed motion asked for (`play`, with its content), stopped, or a get-up begun."""
        self.recorder.motion(controller.engine.time - self._start, event, name, motion, source)

    def status(self) -> dict[str, Any]:
        """For telemetry: the file, frames written and dropped, and the error if one stopped it."""
        recorder = self.recorder
        return _described(self.path, recorder.frames, recorder.dropped, recorder.error)

    def close(self) -> dict[str, Any]:
        """Finish the file (what is buffered, the index); the summary as `status` gives it."""
        summary = self.recorder.close()
        return _described(summary.path, summary.frames, summary.dropped, summary.error)


def _described(path: str, frames: int, dropped: int, error: Exception | None) -> dict[str, Any]:
    """A recording as the protocol tells it (`recording`: docs/protocol.md)."""
    return {
        "path": path,
        "frames": frames,
        "dropped": dropped,
        "error": None if error is None else str(error),
    }


class RecordingShelf:
    """The directory where a robot keeps the recordings clients ask for.

    Held as an absolute path, so that what the robot reports of a recording (its `path`) names
    the file wherever the client was started (the studio's page shows it)."""

    def __init__(self, directory: Path | None) -> None:
        self.directory = None if directory is None else Path(directory).absolute()

    def path(self, name: str | None) -> Path:
        """Where recording `name` goes (a protocol-checked name; None: the date and time).

        Raises `RecordingError` if this robot keeps no recordings or the file exists already.
        """
        if self.directory is None:
            raise RecordingError("this robot keeps no recordings (start it with --recordings-dir)")
        if name is None:
            stamp = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
            name = f"run-{stamp}-{time.monotonic_ns() % 1000:03d}"
        name = name.removesuffix(".mcap")
        path = self.directory / f"{name}.mcap"
        if path.exists():
            raise RecordingError(f"{path} exists already: choose another name")
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise RecordingError(
                f"cannot make the recordings directory {self.directory}: {error.strerror or error}"
            ) from None
        return path
