"""What is in a recording file? `read` turns one into arrays, or says clearly why it cannot.

`read(path)` gives a `RecordedRun`: one row per recorded motion frame (the frames the recorder
dropped are missing rows; `frame_index` numbers them), every channel as NumPy arrays on that
time axis (NaN where a frame lacks a value), the gait changes, and the model settings a physics
replay needs. `RecordedRun.at(time)` finds the frame in force at a moment, for a scrubber.

A file that is not MCAP, an MCAP file that is broken (a failed checksum, a bad record) or that
was not written by quadgait's `Recorder`, raises `RecordingError` naming the file and what is
wrong. A truncated file (its recorder killed, its disk full) raises too, unless
`allow_truncated`: then the frames up to its last complete chunk are read.
"""

from __future__ import annotations

import json
import os
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from quadgait.record import channels
from quadgait.record.recorder import RecordingError

_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class GaitChange:
    """The gait in force from `time` (s) on: its `name`, every parameter, who changed it."""

    time: float
    name: str
    source: str
    parameters: dict[str, Any]


@dataclass(frozen=True)
class MotionEvent:
    """A fixed motion at `time` (s): `event` (`play`, `stop`, `get_up`), its `name`, who made it,
    and for `play` the motion file's content as played."""

    time: float
    event: str
    name: str
    source: str
    motion: dict[str, Any] | None


@dataclass(frozen=True)
class ChannelInfo:
    topic: str
    schema: str
    schema_encoding: str
    message_encoding: str
    messages: int


@dataclass
class RecordedRun:
    """A recording read into arrays; T rows, one per recorded motion frame (SI units).

    time (T,) s since the start; frame_index (T,); joints, targets, speeds, torques (T, 12)
    rad, rad, rad/s, N·m; torso (T, 7) x y z m and the quaternion w x y z, world frame;
    odometry (T, 3) x y m, yaw rad; paws (T, 4, 3) m in `paw_frame`; contacts (T, 4);
    commanded, applied (T, 3) vx vy m/s, wz rad/s; scale (T,); roll, pitch (T,) rad;
    compute (T,) s; late (T,); overruns (T,). `controls` (T, physics steps a frame, 12) rad:
    what the servos acted on at each physics step of the frame ending at each row (MuJoCo's ctrl
    for actuators 0-11; NaN where a row has none: the first, or a robot without them), or None
    when the file has none (hardware, an older recording). `settings`: the model settings
    (robot, frame, timestep, floor_friction, variation, ...). `complete`: False for a truncated
    file.
    """

    path: str
    settings: dict[str, Any]
    start_ns: int
    complete: bool
    joint_names: list[str]
    time: np.ndarray
    frame_index: np.ndarray
    joints: np.ndarray
    targets: np.ndarray
    speeds: np.ndarray
    torques: np.ndarray
    torso: np.ndarray
    odometry: np.ndarray
    paws: np.ndarray
    paw_frame: str
    contacts: np.ndarray
    commanded: np.ndarray
    applied: np.ndarray
    scale: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    compute: np.ndarray
    late: np.ndarray
    overruns: np.ndarray
    dropped: int
    controls: np.ndarray | None = None
    gaits: list[GaitChange] = field(default_factory=list)
    motions: list[MotionEvent] = field(default_factory=list)
    channels: dict[str, ChannelInfo] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.time)

    def at(self, time: float) -> int:
        """The row in force at `time` (s): the last frame at or before it (0 before the first)."""
        return max(0, int(np.searchsorted(self.time, time, side="right")) - 1)

    def gait_at(self, time: float) -> GaitChange | None:
        """The gait in force at `time` (s): the last change at or before it."""
        found = None
        for change in self.gaits:
            if change.time <= time + 1e-12:
                found = change
        return found


def read(path: str | os.PathLike[str], allow_truncated: bool = False) -> RecordedRun:
    """Read a quadgait recording (see the module's docstring)."""
    path = os.fspath(path)
    records, complete, problem = _records(path)
    if not complete and not allow_truncated:
        raise RecordingError(
            f"{path} is truncated ({problem}): its recorder stopped before closing it; "
            "allow_truncated reads it up to its last complete chunk"
        )
    schemas = {r.id: r for r in records if isinstance(r, Schema)}
    found = {r.id: r for r in records if isinstance(r, Channel)}
    metadata = {r.name: r.metadata for r in records if isinstance(r, Metadata)}
    _check_ours(path, metadata, found, schemas)
    ours = metadata[channels.METADATA]
    try:
        settings = json.loads(ours["settings"])
        start_ns = int(ours["start_ns"])
    except (KeyError, ValueError) as error:
        raise RecordingError(f"{path}: its quadgait metadata is unreadable ({error})") from None
    messages: dict[str, list[tuple[int, dict]]] = defaultdict(list)
    for record in records:
        if isinstance(record, Message) and record.channel_id in found:
            topic = found[record.channel_id].topic
            try:
                messages[topic].append((record.log_time, json.loads(record.data)))
            except ValueError:
                raise RecordingError(
                    f"{path}: a message on {topic} at log time {record.log_time} ns is not JSON"
                ) from None
    info = {
        channel.topic: ChannelInfo(
            channel.topic,
            schemas[channel.schema_id].name if channel.schema_id in schemas else "",
            schemas[channel.schema_id].encoding if channel.schema_id in schemas else "",
            channel.message_encoding,
            len(messages.get(channel.topic, [])),
        )
        for channel in found.values()
    }
    if "/timing" not in messages:
        where = "before its first complete chunk" if not complete else "with no motion frame"
        raise RecordingError(f"{path}: a quadgait recording {where}: nothing to read")
    try:
        run = _arrays(path, settings, start_ns, messages)
    except (KeyError, TypeError, ValueError, IndexError) as error:
        raise RecordingError(
            f"{path}: a message lacks what its schema promises ({error})"
        ) from None
    run.complete = complete
    run.channels = info
    summary = metadata.get(channels.SUMMARY)
    if summary is not None:
        run.dropped = int(summary.get("dropped", run.dropped))
    return run


def _records(path: str) -> tuple[list, bool, str]:
    """Every record of the file (those of its chunks included), whether it ended properly,
    and if not, why."""
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as file:
            head = file.read(8)
            file.seek(max(0, size - 8))
            tail = file.read(8)
    except FileNotFoundError:
        raise RecordingError(f"{path}: no such file") from None
    except OSError as error:
        raise RecordingError(f"{path}: cannot be read: {error.strerror or error}") from None
    if size == 0:
        raise RecordingError(f"{path} is empty: not an MCAP recording")
    if head != _MAGIC:
        raise RecordingError(f"{path} is not an MCAP file (it does not start with MCAP's magic)")
    records: list = []
    ended = False
    with open(path, "rb") as file:
        reader = StreamReader(file, validate_crcs=True, record_size_limit=size)
        try:
            for record in reader.records:
                records.append(record)
                ended = ended or isinstance(record, Footer)
        except Exception as error:  # the mcap reader's errors are of many kinds
            problem = str(error) or type(error).__name__
            if tail == _MAGIC:  # it ends as an MCAP file does, yet a record inside is broken
                raise RecordingError(f"{path} is a broken MCAP file: {problem}") from None
            if not records:
                raise RecordingError(f"{path} is a broken MCAP file: {problem}") from None
            return records, False, f"it stops in the middle of a record: {problem}"
    return records, ended, "" if ended else "it has no footer"


def _check_ours(path: str, metadata: dict, found: dict, schemas: dict) -> None:
    if channels.METADATA not in metadata:
        topics = ", ".join(sorted(c.topic for c in found.values())) or "none"
        raise RecordingError(
            f"{path} is an MCAP file but not a quadgait recording: it has no {channels.METADATA!r}"
            f" metadata (its channels: {topics})"
        )
    version = metadata[channels.METADATA].get("format")
    if version != channels.FORMAT:
        raise RecordingError(
            f"{path}: recording format {version!r}; this quadgait reads {channels.FORMAT!r}"
        )
    for channel in found.values():
        expected = channels.TOPICS.get(channel.topic)
        if expected is None:
            continue
        schema = schemas.get(channel.schema_id)
        if (
            channel.message_encoding != "json"
            or schema is None
            or schema.name != expected
            or schema.encoding != "jsonschema"
        ):
            raise RecordingError(
                f"{path}: channel {channel.topic} is not JSON with the {expected} JSON schema"
            )


def _floats(rows: list, default_shape: tuple[int, ...]) -> np.ndarray:
    """Rows of numbers (None: NaN; a missing row: NaN) as one float array."""
    out = np.full((len(rows), *default_shape), np.nan)
    for index, row in enumerate(rows):
        if row is not None:
            out[index] = np.array(row, dtype=float).reshape(default_shape)
    return out


def _arrays(path: str, settings: dict, start_ns: int, messages: dict) -> RecordedRun:
    timing = sorted(messages["/timing"], key=lambda item: item[0])
    times = [log_time for log_time, _ in timing]
    row_of = {log_time: row for row, log_time in enumerate(times)}
    count = len(times)

    def per_row(topic: str, take) -> list:
        rows: list = [None] * count
        for log_time, message in messages.get(topic, []):
            row = row_of.get(log_time)
            if row is not None:
                rows[row] = take(message)
        return rows

    joint_names = list(settings.get("joint_names", []))
    joint_states = per_row("/joint_states", lambda m: m)

    def joint_field(name: str) -> np.ndarray:
        return _floats([None if m is None else m.get(name) for m in joint_states], (12,))

    def transform(child: str):
        def take(message: dict):
            for one in message["transforms"]:
                if one["child_frame_id"] == child:
                    t, r = one["translation"], one["rotation"]
                    return [t["x"], t["y"], t["z"], r["w"], r["x"], r["y"], r["z"]]
            return None

        return _floats(per_row("/tf", take), (7,))

    odometry_pose = transform(channels.BODY_ODOMETRY)
    # The heading from its quaternion lies in (-2π, 2π]; odometry's own keeps counting turns.
    yaw = 2 * np.arctan2(odometry_pose[:, 6], odometry_pose[:, 3])
    known = np.isfinite(yaw)
    yaw[known] = np.unwrap(yaw[known])
    odometry = np.stack((odometry_pose[:, 0], odometry_pose[:, 1], yaw), axis=-1)
    paw_messages = messages.get("/paws", [])
    paw_frame = paw_messages[0][1]["frame_id"] if paw_messages else channels.WORLD
    paws = _floats(
        per_row(
            "/paws",
            lambda m: [[p["position"][a] for a in "xyz"] for p in m["poses"]],
        ),
        (4, 3),
    )
    contact_rows = per_row("/paws/contact", lambda m: m["contact"])
    contacts = np.array([row or [False] * 4 for row in contact_rows], dtype=bool).reshape(-1, 4)
    command = per_row("/command", lambda m: m)

    def velocity(which: str) -> np.ndarray:
        return _floats(
            [None if m is None else [m[which][k] for k in ("vx", "vy", "wz")] for m in command],
            (3,),
        )

    tilt = per_row("/tilt", lambda m: (m["roll"], m["pitch"]))
    control_rows = per_row("/servo_controls", lambda m: m["controls"])
    steps = max((len(row) for row in control_rows if row is not None), default=0)
    controls = _floats(control_rows, (steps, 12)) if steps else None
    timing_messages = [message for _, message in timing]
    gaits = [
        GaitChange((log_time - start_ns) / 1e9, m["name"], m["source"], m["parameters"])
        for log_time, m in sorted(messages.get("/gait", []), key=lambda item: item[0])
    ]
    motions = [
        MotionEvent(
            (log_time - start_ns) / 1e9, m["event"], m["name"], m["source"], m.get("motion")
        )
        for log_time, m in sorted(messages.get("/motion", []), key=lambda item: item[0])
    ]
    return RecordedRun(
        path=path,
        settings=settings,
        start_ns=start_ns,
        complete=True,
        joint_names=joint_names,
        time=(np.array(times, dtype=np.int64) - start_ns) / 1e9,
        frame_index=np.array([m["frame"] for m in timing_messages], dtype=np.int64),
        joints=joint_field("position"),
        targets=joint_field("target"),
        speeds=joint_field("velocity"),
        torques=joint_field("effort"),
        torso=transform(channels.BODY),
        odometry=odometry,
        paws=paws,
        paw_frame=paw_frame,
        contacts=contacts,
        commanded=velocity("commanded"),
        applied=velocity("applied"),
        scale=_floats([None if m is None else m["scale"] for m in command], ()),
        roll=_floats([None if t is None else t[0] for t in tilt], ()),
        pitch=_floats([None if t is None else t[1] for t in tilt], ()),
        compute=_floats([m.get("compute") for m in timing_messages], ()),
        late=np.array([bool(m.get("late")) for m in timing_messages], dtype=bool),
        overruns=np.array([int(m.get("overruns") or 0) for m in timing_messages]),
        dropped=int(timing_messages[-1].get("dropped") or 0),
        controls=controls,
        gaits=gaits,
        motions=motions,
    )
