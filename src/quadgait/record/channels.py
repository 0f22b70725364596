"""What is in a recording, and in what shape? The channels, their JSON schemas and messages.

Every channel is JSON-encoded with a JSON schema, so Foxglove's panels read it without set-up:
`/tf` is `foxglove.FrameTransforms` (its 3D panel draws the frames), `/paws` is
`foxglove.PosesInFrame`; the others are quadgait's own schemas, which the Plot, State
Transitions and Raw Messages panels read by field path (`/joint_states.position[0]`).
SI units; frames as the README's conventions (REP-103: x forward, y left, z up).

Each message carries `timestamp` ({sec, nsec}, as Foxglove's schemas) equal to its log time.
The list of channels, their fields and units is docs/recordings.md.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from quadgait.posture import yaw_roll_pitch

FORMAT = "quadgait-recording/1"
"""The `format` in a recording's `quadgait` metadata: its layout, for readers to check."""
METADATA = "quadgait"
"""The name of the metadata record holding the format and the model settings."""
SUMMARY = "quadgait.summary"
"""The name of the metadata record written on closing: frames written, frames dropped."""
WORLD = "world"
"""The world frame: where the robot started, z up from the floor."""
BODY = "body"
"""The torso's frame (REP-103 body axes) as the body measures it."""
BODY_ODOMETRY = "body_odometry"
"""The torso's frame where odometry (dead reckoning, paper §8) puts it, on the floor."""


MOTION_EVENTS = ("play", "stop", "get_up")
"""A `/motion` message's `event`: a motion asked for, one stopped, a get-up the robot began."""


def _number(description: str) -> dict:
    return {"type": "number", "description": description}


def _numbers(description: str) -> dict:
    return {"type": "array", "items": {"type": ["number", "null"]}, "description": description}


_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
    "description": "log time of the motion frame",
}
_VECTOR3 = {
    "title": "foxglove.Vector3",
    "type": "object",
    "properties": {axis: _number(f"{axis}, m") for axis in "xyz"},
}
_QUATERNION = {
    "title": "foxglove.Quaternion",
    "type": "object",
    "properties": {axis: _number(f"{axis} component") for axis in "xyzw"},
}
_VELOCITY = {
    "type": "object",
    "properties": {
        "vx": _number("forward, m/s"),
        "vy": _number("left, m/s"),
        "wz": _number("turn, counter-clockwise, rad/s"),
    },
}


def _schema(title: str, description: str, properties: dict) -> dict:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {"timestamp": _TIME, **properties},
    }


SCHEMAS: dict[str, dict] = {
    "quadgait.JointStates": _schema(
        "quadgait.JointStates",
        "The twelve joints, in the robot file's order (sensor_msgs/JointState's names, and the "
        "targets the engine sent)",
        {
            "name": {"type": "array", "items": {"type": "string"}},
            "position": _numbers("measured joint angles, rad"),
            "velocity": _numbers("measured joint speeds, rad/s"),
            "effort": _numbers("torques at the joints, N·m"),
            "target": _numbers("joint targets sent this frame, rad"),
        },
    ),
    "foxglove.FrameTransforms": {
        "title": "foxglove.FrameTransforms",
        "description": "world -> body (measured) and world -> body_odometry (dead reckoning)",
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "items": {
                    "title": "foxglove.FrameTransform",
                    "type": "object",
                    "properties": {
                        "timestamp": _TIME,
                        "parent_frame_id": {"type": "string"},
                        "child_frame_id": {"type": "string"},
                        "translation": _VECTOR3,
                        "rotation": _QUATERNION,
                    },
                },
            }
        },
    },
    "foxglove.PosesInFrame": _schema(
        "foxglove.PosesInFrame",
        "The paws' lowest points (fl, fr, rl, rr), orientation unused",
        {
            "frame_id": {"type": "string"},
            "poses": {
                "type": "array",
                "items": {
                    "title": "foxglove.Pose",
                    "type": "object",
                    "properties": {"position": _VECTOR3, "orientation": _QUATERNION},
                },
            },
        },
    ),
    "quadgait.Contacts": _schema(
        "quadgait.Contacts",
        "Whether each paw bears load",
        {
            "legs": {"type": "array", "items": {"type": "string"}},
            "contact": {"type": "array", "items": {"type": "boolean"}},
        },
    ),
    "quadgait.Command": _schema(
        "quadgait.Command",
        "The walk command asked for, and the one applied after scaling into the step limits",
        {
            "commanded": _VELOCITY,
            "applied": _VELOCITY,
            "scale": _number("applied = scale × commanded (1: not clipped)"),
            "clipped": {"type": "boolean"},
        },
    ),
    "quadgait.Tilt": _schema(
        "quadgait.Tilt",
        "The torso's roll and pitch (Z-Y-X Euler angles, REP-103)",
        {"roll": _number("roll, rad"), "pitch": _number("pitch, rad (nose down positive)")},
    ),
    "quadgait.FrameTiming": _schema(
        "quadgait.FrameTiming",
        "The motion frame's timing",
        {
            "frame": {"type": "integer", "description": "motion frame number"},
            "compute": _number("the frame's compute time, s"),
            "late": {"type": "boolean", "description": "this frame started more than a frame late"},
            "overruns": {"type": "integer", "description": "late frames so far"},
            "dropped": {"type": "integer", "description": "frames the recorder dropped so far"},
        },
    ),
    "quadgait.ServoControls": _schema(
        "quadgait.ServoControls",
        "What the servos acted on at each physics step of the frame that ends at this message's "
        "time: MuJoCo's ctrl for the twelve servos (actuators 0-11 of `quadgait export mjcf`), "
        "after the command pipeline's latency and the target's speed term. Plain MuJoCo fed "
        "these, step by step, replays the run.",
        {
            "step": _number("the physics time step, s"),
            "controls": {
                "type": "array",
                "items": _numbers("one physics step's twelve controls, rad"),
                "description": "one row per physics step of the frame, in order",
            },
        },
    ),
    "quadgait.Gait": _schema(
        "quadgait.Gait",
        "The gait in force from this moment, on every change",
        {
            "source": {"type": "string", "description": "who changed it"},
            "name": {"type": "string"},
            "parameters": {"type": "object", "description": "every parameter (paper §5), SI"},
        },
    ),
    "quadgait.Motion": _schema(
        "quadgait.Motion",
        "A fixed motion asked for, stopped, or begun by the robot itself (a get-up after a fall)",
        {
            "event": {"type": "string", "enum": list(MOTION_EVENTS)},
            "name": {"type": "string", "description": "the motion's name"},
            "source": {"type": "string", "description": "who asked (the robot: itself)"},
            "motion": {
                "type": ["object", "null"],
                "description": "the motion file's content as played (play), else null",
            },
        },
    ),
}
"""Schema name -> JSON schema."""

TOPICS: dict[str, str] = {
    "/joint_states": "quadgait.JointStates",
    "/tf": "foxglove.FrameTransforms",
    "/paws": "foxglove.PosesInFrame",
    "/paws/contact": "quadgait.Contacts",
    "/command": "quadgait.Command",
    "/tilt": "quadgait.Tilt",
    "/timing": "quadgait.FrameTiming",
    "/servo_controls": "quadgait.ServoControls",
    "/gait": "quadgait.Gait",
    "/motion": "quadgait.Motion",
}
"""Topic -> schema name, in the order they are registered."""


def stamp(log_time: int) -> dict[str, int]:
    return {"sec": log_time // 1_000_000_000, "nsec": log_time % 1_000_000_000}


def values(array: np.ndarray | None) -> list | None:
    """A JSON list of an array's numbers (non-finite ones as null: JSON has no NaN)."""
    if array is None:
        return None
    if not np.isfinite(array).all():
        return np.where(np.isfinite(array), array, None).tolist()
    return array.tolist()


def scalar(value: float | None) -> float | None:
    """A JSON number (None for a missing or non-finite one)."""
    if value is None or not math.isfinite(value):
        return None
    return float(value)


def _xyz(vector: Sequence[float]) -> dict[str, float]:
    return {"x": vector[0], "y": vector[1], "z": vector[2]}


def _transform(time: dict, child: str, position: Sequence[float], wxyz: Sequence[float]) -> dict:
    w, x, y, z = wxyz
    return {
        "timestamp": time,
        "parent_frame_id": WORLD,
        "child_frame_id": child,
        "translation": _xyz(position),
        "rotation": {"x": x, "y": y, "z": z, "w": w},
    }


def _velocity(command: Sequence[float]) -> dict[str, float]:
    return {"vx": command[0], "vy": command[1], "wz": command[2]}


def encode_frame(
    log_time: int, frame: dict[str, Any], joint_names: list[str], legs: list[str], paw_frame: str
) -> list[tuple[str, bytes]]:
    """One motion frame's (topic, JSON) messages, from `Recorder.frame`'s arrays."""
    time = stamp(log_time)
    messages: list[tuple[str, dict]] = []
    joints = {
        "name": joint_names,
        "position": values(frame["joints"]),
        "target": values(frame["targets"]),
    }
    for key, field in (("speeds", "velocity"), ("torques", "effort")):
        if frame[key] is not None:
            joints[field] = values(frame[key])
    messages.append(("/joint_states", {"timestamp": time, **joints}))
    torso, odometry = frame["torso"], frame["odometry"]
    transforms = []
    if torso is not None:
        transforms.append(_transform(time, BODY, values(torso[:3]), values(torso[3:7])))
    if odometry is not None:
        x, y, yaw = odometry.tolist()
        rotation = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        transforms.append(_transform(time, BODY_ODOMETRY, (x, y, 0.0), rotation))
    if transforms:
        messages.append(("/tf", {"transforms": transforms}))
    if frame["paws"] is not None:
        level = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
        poses = [{"position": _xyz(paw), "orientation": level} for paw in values(frame["paws"])]
        messages.append(("/paws", {"timestamp": time, "frame_id": paw_frame, "poses": poses}))
    if frame["contacts"] is not None:
        contact = [bool(c) for c in frame["contacts"]]
        messages.append(("/paws/contact", {"timestamp": time, "legs": legs, "contact": contact}))
    if frame["commanded"] is not None or frame["applied"] is not None:
        commanded = frame["commanded"] if frame["commanded"] is not None else frame["applied"]
        applied = frame["applied"] if frame["applied"] is not None else commanded
        scale = 1.0 if frame["scale"] is None else float(frame["scale"])
        command = {
            "commanded": _velocity(values(commanded)),
            "applied": _velocity(values(applied)),
            "scale": scalar(scale),
            "clipped": bool(scale < 1.0),
        }
        messages.append(("/command", {"timestamp": time, **command}))
    tilt = frame["tilt"]
    if tilt is None and torso is not None:
        _, roll, pitch = yaw_roll_pitch(torso[3:7])
        tilt = (float(roll), float(pitch))
    if tilt is not None:
        roll, pitch = scalar(tilt[0]), scalar(tilt[1])
        messages.append(("/tilt", {"timestamp": time, "roll": roll, "pitch": pitch}))
    timing = {
        "frame": frame["index"],
        "compute": scalar(frame["compute"]),
        "late": frame["late"],
        "overruns": frame["overruns"],
        "dropped": frame["dropped"],
    }
    messages.append(("/timing", {"timestamp": time, **timing}))
    if frame["controls"] is not None:
        step = scalar(frame["step"])
        controls = values(frame["controls"])
        message = {"timestamp": time, "step": step, "controls": controls}
        messages.append(("/servo_controls", message))
    return [(topic, _json(message)) for topic, message in messages]


def encode_gait(log_time: int, name: str, parameters: dict, source: str) -> bytes:
    message = {"timestamp": stamp(log_time), "source": source, "name": name}
    return _json({**message, "parameters": parameters})


def encode_motion(log_time: int, event: str, name: str, motion: dict | None, source: str) -> bytes:
    """A `/motion` message: `event` one of `MOTION_EVENTS`."""
    if event not in MOTION_EVENTS:
        raise ValueError(f"a motion event is one of {', '.join(MOTION_EVENTS)}, got {event!r}")
    message = {
        "timestamp": stamp(log_time),
        "event": event,
        "name": name,
        "source": source,
        "motion": motion,
    }
    return _json(message)


def _json(message: dict) -> bytes:
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
