"""How is a run recorded without slowing it? The `Recorder`: frames in, an MCAP file out.

The caller (a control loop, a simulated run) calls `frame(...)` once per motion frame with
plain arrays. That call only copies them into a bounded buffer; a writer thread encodes the
messages (`quadgait.record.channels`) and writes them. A full buffer drops the frame and counts
it (`dropped`): the caller never waits, unless it asked to (`blocking=True`, for offline
writers such as `quadgait walk`, where nothing is real-time). Gait changes are never dropped.

The file is chunked (zstd) and a chunk is closed every `chunk_seconds` of recorded time or
of wall time, whichever comes first, and written straight to the operating system: a recorder
killed with SIGKILL leaves a file readable up to its last complete chunk
(`quadgait.record.read(path, allow_truncated=True)`).

An unwritable path or a full disk at the start raises `RecordingError` at construction. A
write that fails later (a full disk) stops the recording; the error is kept, not raised into
the caller's loop: the caller asks `error` (or reads it in `close()`'s summary).
"""

from __future__ import annotations

import collections
import json
import os
import threading
import time as clock
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer

from quadgait import __version__
from quadgait.gait import Gait
from quadgait.record import channels

LEGS = ("fl", "fr", "rl", "rr")


class RecordingError(ValueError):
    """A recording cannot be written or read; the message names the file and what is wrong."""


@dataclass(frozen=True)
class RecordingSummary:
    """What a closed recorder wrote: frames written and dropped, and the error if one stopped
    it (None: the file is complete)."""

    path: str
    frames: int
    dropped: int
    error: RecordingError | None


_FIELDS = (
    "joints",
    "targets",
    "speeds",
    "torques",
    "torso",
    "odometry",
    "paws",
    "contacts",
    "commanded",
    "applied",
    "controls",
)


class Recorder:
    """Record motion frames to an MCAP file (see the module's docstring).

    `joint_names`: the 12 joints in the robot file's order. `settings`: what a physics replay
    needs, JSON-serialisable: at least `robot` (its name) and `frame` (s); the simulator adds
    `timestep`, `floor_friction` and `variation`. `paw_frame`: the frame the paw positions are
    given in (`world`, or `body`). `start_ns`: the log time of time 0 (ns since the Unix
    epoch; now by default). `buffer_frames`: frames the buffer holds before dropping.
    `writer_setup`: called first in the writer thread (a real-time caller makes it an ordinary
    thread there: `quadgait.scheduling.background`).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        joint_names: Sequence[str],
        settings: Mapping[str, Any],
        *,
        paw_frame: str = channels.WORLD,
        start_ns: int | None = None,
        buffer_frames: int = 1000,
        chunk_seconds: float = 1.0,
        blocking: bool = False,
        writer_setup: Callable[[], None] | None = None,
    ) -> None:
        self.path = os.fspath(path)
        self.joint_names = [str(name) for name in joint_names]
        if len(self.joint_names) != 12:
            raise ValueError(f"a recording needs 12 joint names, got {len(self.joint_names)}")
        for key in ("robot", "frame"):
            if key not in settings:
                raise ValueError(f"a recording's settings need {key!r}")
        self.settings = {**settings, "joint_names": self.joint_names, "legs": list(LEGS)}
        self.paw_frame = paw_frame
        self.start_ns = clock.time_ns() if start_ns is None else int(start_ns)
        self.chunk_seconds = chunk_seconds
        self.blocking = blocking
        self._writer_setup = writer_setup
        self._capacity = buffer_frames
        self._buffer: collections.deque = collections.deque()
        self._room = threading.Condition()
        self.frames = 0  # frames written by the writer thread
        self.dropped = 0  # frames the buffer had no room for
        self._calls = 0  # frames offered: the default frame number
        self.error: RecordingError | None = None
        self._closing = False
        self._file = _open(self.path)
        try:
            self._writer = _start(self._file, self.settings, self.start_ns)
        except OSError as error:
            self._file.close()
            reason = error.strerror or error
            raise RecordingError(f"cannot record to {self.path}: {reason}") from None
        self._thread = threading.Thread(target=self._write_all, name="recorder", daemon=True)
        self._thread.start()

    # -- the caller's side: copies into the buffer, nothing more --------------------------------

    def frame(
        self,
        time: float,
        joints: np.ndarray,
        targets: np.ndarray,
        *,
        speeds: np.ndarray | None = None,
        torques: np.ndarray | None = None,
        torso: np.ndarray | None = None,
        odometry: Sequence[float] | None = None,
        paws: np.ndarray | None = None,
        contacts: np.ndarray | None = None,
        commanded: Sequence[float] | None = None,
        applied: Sequence[float] | None = None,
        scale: float | None = None,
        tilt: tuple[float, float] | None = None,
        index: int | None = None,
        compute: float | None = None,
        late: bool = False,
        overruns: int = 0,
        controls: np.ndarray | None = None,
    ) -> bool:
        """Record one motion frame at `time` (s since the recording's start); False if it
        was dropped (buffer full, or the recording stopped on an error).

        joints, targets, speeds, torques (12,): rad, rad, rad/s, N·m; torso (7,): x y z m and
        the quaternion w x y z in the world frame; odometry (3,): x y m, yaw rad; paws (4, 3)
        m in `paw_frame`; contacts (4,) bool; commanded and applied (3,): vx vy m/s, wz rad/s;
        scale: applied / commanded; tilt: (roll, pitch) rad, from the torso if None; index:
        the motion frame number (by default, how many frames were offered before); compute:
        the frame's compute time, s; late: it overran; overruns: the count so far; controls
        (physics steps of the frame, 12): what the servos acted on at each of its physics steps
        (a simulation's MuJoCo ctrl; hardware has none).
        """
        number = self._calls if index is None else int(index)
        self._calls += 1
        if self.error is not None or self._closing:
            self.dropped += 1
            return False
        arrays = (joints, targets, speeds, torques, torso, odometry, paws, contacts)
        copies = tuple(None if a is None else np.array(a, dtype=float) for a in arrays)
        commands = tuple(
            None if a is None else np.array(a, dtype=float) for a in (commanded, applied)
        )
        steps = None if controls is None else np.array(controls, dtype=float).reshape(-1, 12)
        item = (
            "frame",
            float(time),
            (*copies, *commands, steps),
            (scale, tilt, number, compute, bool(late), int(overruns)),
        )
        return self._put(item, droppable=True)

    def gait(self, time: float, gait: Gait | Mapping[str, Any], source: str) -> None:
        """Record the gait in force from `time` on (every parameter), and who changed it
        (`walk`, `studio`, a client's name...). Never dropped."""
        parameters = gait.model_dump(mode="json") if isinstance(gait, Gait) else dict(gait)
        json.dumps(parameters)  # not serialisable: fail here, in the caller, not in the writer
        self._put(("gait", float(time), parameters, str(source)), droppable=False)

    def motion(
        self, time: float, event: str, name: str, motion: Mapping[str, Any] | None, source: str
    ) -> None:
        """Record a fixed motion's `event` at `time` (`channels.MOTION_EVENTS`: asked for, with
        the motion file's content as played; stopped; a get-up the robot began), and who made
        it. Never dropped."""
        if event not in channels.MOTION_EVENTS:
            raise ValueError(f"a motion event is one of {channels.MOTION_EVENTS}, got {event!r}")
        content = None if motion is None else dict(motion)
        json.dumps(content)  # not serialisable: fail here, in the caller, not in the writer
        self._put(("motion", float(time), event, str(name), content, str(source)), False)

    def _put(self, item: tuple, droppable: bool) -> bool:
        buffer = self._buffer
        if droppable and len(buffer) >= self._capacity:
            if not self.blocking:
                self.dropped += 1
                return False
            with self._room:
                while len(buffer) >= self._capacity and self.error is None:
                    self._room.wait(0.1)
            if self.error is not None:
                self.dropped += 1
                return False
        buffer.append(item)  # a deque's append is atomic: no lock on the caller's side
        return True

    # -- the writer thread ----------------------------------------------------------------------

    def _write_all(self) -> None:
        if self._writer_setup is not None:
            self._writer_setup()
        buffer = self._buffer
        last_chunk = (0.0, clock.monotonic())  # (recorded time, wall time) of the last chunk
        while True:
            try:
                item = buffer.popleft()
            except IndexError:
                if self._closing:
                    return
                clock.sleep(0.01)
                continue
            if self.blocking:
                with self._room:
                    self._room.notify()
            if self.error is not None:
                continue  # stopped: drain the buffer, write nothing
            try:
                recorded = self._write(item)
                now = clock.monotonic()
                if (
                    recorded - last_chunk[0] >= self.chunk_seconds
                    or now - last_chunk[1] >= self.chunk_seconds
                ):
                    self._writer.flush()  # close the chunk: it is now safe from a SIGKILL
                    last_chunk = (recorded, now)
            except Exception as error:  # a full disk, an I/O error: keep it for the caller
                reason = error.strerror if isinstance(error, OSError) else repr(error)
                self.error = RecordingError(
                    f"recording to {self.path} stopped after {self.frames} frames: {reason}"
                )
            clock.sleep(0)  # let the caller's thread have the interpreter between frames

    def _write(self, item: tuple) -> float:
        kind, time = item[0], item[1]
        log_time = self.start_ns + round(time * 1e9)
        if kind == "gait":
            parameters, source = item[2], item[3]
            name = str(parameters.get("name", ""))
            data = channels.encode_gait(log_time, name, parameters, source)
            self._writer.add_message(self._channel["/gait"], log_time, data, log_time)
            return time
        if kind == "motion":
            event, name, content, source = item[2:]
            data = channels.encode_motion(log_time, event, name, content, source)
            self._writer.add_message(self._channel["/motion"], log_time, data, log_time)
            return time
        arrays, (scale, tilt, index, compute, late, overruns) = item[2], item[3]
        frame = dict(zip(_FIELDS, arrays, strict=True))
        frame.update(
            scale=scale,
            tilt=tilt,
            index=index,
            compute=compute,
            late=late,
            overruns=overruns,
            dropped=self.dropped,
        )
        if frame["controls"] is not None:
            frame["step"] = float(self.settings["frame"]) / len(frame["controls"])
        messages = channels.encode_frame(
            log_time, frame, self.joint_names, list(LEGS), self.paw_frame
        )
        for topic, data in messages:
            self._writer.add_message(self._channel[topic], log_time, data, log_time)
        self.frames += 1
        return time

    @property
    def _channel(self) -> dict[str, int]:
        return self._writer.channel_ids

    # -- closing --------------------------------------------------------------------------------

    def close(self) -> RecordingSummary:
        """Write what is buffered, the summary and the index; close the file. Safe to call
        twice. The summary holds the error if one stopped the recording."""
        if not self._closing:
            self._closing = True
            self._thread.join()
            try:
                if self.error is None:
                    summary = {"frames": str(self.frames), "dropped": str(self.dropped)}
                    self._writer.add_metadata(channels.SUMMARY, summary)
                    self._writer.finish()
            except OSError as error:
                self.error = RecordingError(
                    f"recording to {self.path} could not be finished: {error.strerror or error}"
                )
            finally:
                self._file.close()
        return RecordingSummary(self.path, self.frames, self.dropped, self.error)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exception: object) -> None:
        self.close()


class _DirectFile:
    """A file the MCAP writer writes to with no buffer of ours: each record set it writes (a
    whole chunk, say) is with the operating system when `write` returns."""

    def __init__(self, descriptor: int) -> None:
        self.descriptor = descriptor
        self.position = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self.descriptor, view)
            view = view[written:]
        self.position += len(data)
        return len(data)

    def tell(self) -> int:
        return self.position

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self.descriptor >= 0:
            os.close(self.descriptor)
            self.descriptor = -1


def _open(path: str) -> _DirectFile:
    try:
        descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    except OSError as error:
        raise RecordingError(f"cannot record to {path}: {error.strerror or error}") from None
    return _DirectFile(descriptor)


class _Writer(Writer):
    """The MCAP writer, knowing its channels by topic."""

    channel_ids: dict[str, int]


def _start(file: _DirectFile, settings: dict, start_ns: int) -> _Writer:
    """Begin the file: header, the settings as metadata, the schemas and channels; all
    written before the first frame, so that an unwritable file fails here."""
    writer = _Writer(file, chunk_size=1 << 20, compression=CompressionType.ZSTD)
    writer.start(profile="", library=f"quadgait {__version__}")
    metadata = {
        "format": channels.FORMAT,
        "start_ns": str(start_ns),
        "settings": json.dumps(settings),
    }
    writer.add_metadata(channels.METADATA, metadata)
    writer.channel_ids = {}
    schema_ids = {}
    for topic, name in channels.TOPICS.items():
        if name not in schema_ids:
            data = json.dumps(channels.SCHEMAS[name]).encode()
            schema_ids[name] = writer.register_schema(name, SchemaEncoding.JSONSchema, data)
        writer.channel_ids[topic] = writer.register_channel(
            topic, MessageEncoding.JSON, schema_ids[name]
        )
    return writer
