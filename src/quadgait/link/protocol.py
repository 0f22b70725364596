"""What do the robot and its clients say to each other? The live-tuning protocol, version 1.

TCP, one JSON object per line (UTF-8, at most `MAX_LINE` bytes with its newline), so `nc`
works for debugging. The full description is docs/protocol.md. This module is the codec and
the validation of requests; it knows nothing of sockets or of the robot.

A request is ``{"type": "...", "id": ..., ...fields}``; `decode` turns one line into a
`Request` whose fields are validated, or raises `ProtocolError` with a code and a message
naming the offending field. Here a gait change is only checked to be an object of parameters:
its values are validated by the robot against the gait it walks (`Controller.prepare`: the
change goes through `Gait.replace`, i.e. `gait.parse`, the same validation as gait files, and
the engine's checks for this robot), and a refusal there has the code `invalid_gait`.

`reply`, `failure` and `telemetry` build the robot's messages; `encode` writes any message as
one line and refuses NaN and infinity.
"""

from __future__ import annotations

import ipaddress
import json
import math
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from quadgait.command import COMMAND_BOUNDS, CommandError, check_field

if TYPE_CHECKING:  # the client must not load the gait model (pydantic, numpy) to talk
    from quadgait.gait import GaitError

VERSION = 1
DEFAULT_PORT = 7710
"""The robot's TCP port unless told otherwise."""
MAX_LINE = 64 * 1024
"""Longest accepted line in bytes, newline included."""
MAX_TELEMETRY_RATE = 125.0
"""Telemetry can be sent at most once per 8 ms motion frame, Hz."""


def is_loopback(host: str) -> bool:
    """Whether a server bound to `host` is reachable from this machine only: 127.0.0.0/8, ::1,
    localhost. Beyond it (0.0.0.0 included) the robot asks for a token and the studio's page for
    a secret."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


GAIT_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
"""Names of gaits kept on the robot: safe as file names."""

TYPES = (
    "hello",
    "set_gait",
    "set_command",
    "get_state",
    "subscribe",
    "save_gait",
    "load_gait",
    "list_gaits",
    "stop",
    "reset",
    "set_calibration",
    "get_calibration",
    "get_step_limits",
    "start_recording",
    "stop_recording",
    "play_motion",
    "stop_motion",
    "list_motions",
    "calibrate_servos",
)


class ProtocolError(ValueError):
    """A request the robot will not act on. `code` is one of the codes in docs/protocol.md."""

    def __init__(self, code: str, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
        self.field = field
        self.request_id: Any = None  # the request's id, when the line had one


@dataclass(frozen=True)
class Request:
    """A decoded, validated request."""

    type: str
    id: Any = None
    fields: dict[str, Any] = field(default_factory=dict)


def decode(line: bytes) -> Request:
    """One received line (bytes, newline optional) -> `Request`, or `ProtocolError`.

    The error carries the request's id when the line was a JSON object with one, so that the
    reply can echo it (`ProtocolError.request_id`).
    """
    if len(line) > MAX_LINE:
        raise ProtocolError("line_too_long", f"a line may hold at most {MAX_LINE} bytes")
    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ProtocolError("bad_encoding", f"a line must be UTF-8: {error.reason}") from None
    try:
        message = json.loads(text, parse_constant=_no_constants)
    except (json.JSONDecodeError, RecursionError) as error:
        reason = error.msg if isinstance(error, json.JSONDecodeError) else "nested too deeply"
        raise ProtocolError("bad_json", f"not valid JSON: {reason}") from None
    except ProtocolError:
        raise
    if not isinstance(message, dict):
        raise ProtocolError("not_an_object", 'a request is a JSON object {"type": ...}')
    request_id = message.get("id")
    try:
        if not (request_id is None or isinstance(request_id, str | int | float)):
            raise ProtocolError("bad_field", "id must be a string or a number", "id")
        kind = message.get("type")
        if kind not in TYPES:
            raise ProtocolError(
                "unknown_type",
                f"type must be one of {', '.join(TYPES)}; got {kind!r}",
                "type",
            )
        fields = {key: value for key, value in message.items() if key not in ("type", "id")}
        return Request(kind, request_id, _VALIDATORS[kind](fields))
    except ProtocolError as error:
        error.request_id = request_id
        raise


def encode(message: dict[str, Any]) -> bytes:
    """A message as one UTF-8 JSON line. Raises ValueError for NaN or infinite numbers."""
    return (json.dumps(message, allow_nan=False, separators=(",", ":")) + "\n").encode("utf-8")


def reply(request: Request, **result: Any) -> dict[str, Any]:
    return {"type": "reply", "id": request.id, "ok": True, "result": result}


def failure(error: ProtocolError, request_id: Any = None) -> dict[str, Any]:
    detail = {"code": error.code, "message": error.message}
    if error.field is not None:
        detail["field"] = error.field
    if error.request_id is not None:
        request_id = error.request_id
    return {"type": "reply", "id": request_id, "ok": False, "error": detail}


def telemetry(**values: Any) -> dict[str, Any]:
    return {"type": "telemetry", **values}


def _no_constants(name: str) -> None:
    raise ProtocolError("bad_json", f"{name} is not a number JSON allows")


def _only(fields: dict[str, Any], allowed: tuple[str, ...], kind: str) -> None:
    for key in fields:
        if key not in allowed:
            expected = ", ".join(allowed) if allowed else "no other fields"
            raise ProtocolError("bad_field", f"{kind} takes {expected}; got {key!r}", key)


def _number(fields: dict[str, Any], key: str, low: float, high: float, default: float) -> float:
    value = fields.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ProtocolError("bad_field", f"{key} must be a number, got {value!r}", key)
    if not (math.isfinite(value) and low <= value <= high):
        raise ProtocolError(
            "out_of_range", f"{key} = {value!r} is outside {low:g} to {high:g}", key
        )
    return float(value)


def _hello(fields: dict[str, Any]) -> dict[str, Any]:
    _only(fields, ("version", "token", "client"), "hello")
    version = fields.get("version", VERSION)
    if version != VERSION:
        raise ProtocolError(
            "unsupported_version",
            f"this robot speaks protocol {VERSION}, not {version!r}",
            "version",
        )
    for key in ("token", "client"):
        if key in fields and not isinstance(fields[key], str):
            raise ProtocolError("bad_field", f"{key} must be a string", key)
    return dict(fields)


def _object(kind: str, key: str, what: str):
    """A request whose one field `key` must be a non-empty object (`what` says of what)."""

    def validate(fields: dict[str, Any]) -> dict[str, Any]:
        _only(fields, (key,), kind)
        value = fields.get(key)
        if not isinstance(value, dict) or not value:
            raise ProtocolError("bad_field", f"{key} must be an object {what}", key)
        return {key: value}

    return validate


_set_gait = _object("set_gait", "gait", 'of parameters to change, e.g. {"beta": 0.5}')
_set_calibration = _object(
    "set_calibration",
    "calibration",
    'of a calibration\'s fields, e.g. {"model": "affine", "coefficients": [...]}',
)


def _set_command(fields: dict[str, Any]) -> dict[str, Any]:
    _only(fields, tuple(COMMAND_BOUNDS), "set_command")
    command = {}
    for key in COMMAND_BOUNDS:
        value = fields.get(key, 0.0)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ProtocolError("bad_field", f"{key} must be a number, got {value!r}", key)
        try:  # the range: the one check of the one table, quadgait.command's
            command[key] = check_field(key, value)
        except CommandError as error:
            raise ProtocolError("out_of_range", str(error), key) from None
    return command


def _subscribe(fields: dict[str, Any]) -> dict[str, Any]:
    _only(fields, ("rate",), "subscribe")
    return {"rate": _number(fields, "rate", 0.0, MAX_TELEMETRY_RATE, 10.0)}


def _named(kind: str, required: bool = True):
    """A request whose one field is a name safe as a file name (optional if not `required`)."""

    def validate(fields: dict[str, Any]) -> dict[str, Any]:
        _only(fields, ("name",), kind)
        name = fields.get("name")
        if name is None and not required:
            return {}
        if not isinstance(name, str) or not GAIT_NAME.match(name):
            raise ProtocolError(
                "bad_field",
                "name must be 1–64 letters, digits, '_', '-' or '.', starting with a letter "
                f"or digit; got {name!r}",
                "name",
            )
        return {"name": name}

    return validate


def _nothing(kind: str):
    def validate(fields: dict[str, Any]) -> dict[str, Any]:
        _only(fields, (), kind)
        return {}

    return validate


def _play_motion(fields: dict[str, Any]) -> dict[str, Any]:
    """`name` (a shipped motion) or `motion` (a motion file's content), exactly one; the
    content itself is validated by the robot (`quadgait.motion.parse`, code `invalid_motion`)."""
    _only(fields, ("name", "motion"), "play_motion")
    if ("name" in fields) == ("motion" in fields):
        raise ProtocolError(
            "bad_field",
            "play_motion takes either name (a shipped motion) or motion (a motion "
            "file's content), exactly one",
            "name",
        )
    if "name" in fields:
        return _named("play_motion")(fields)
    value = fields["motion"]
    if not isinstance(value, dict) or not value:
        raise ProtocolError(
            "bad_field",
            "motion must be an object: a motion file's content (docs/motions.md)",
            "motion",
        )
    return {"motion": value}


SERVO_ACTIONS = (
    "status",
    "start",
    "nudge",
    "offset",
    "test",
    "confirm",
    "next",
    "back",
    "save",
    "cancel",
)
"""The steps of `calibrate_servos` (`quadgait.hardware.servo_guide.Guide.act`)."""
SERVO_DEGREES = 20.0
"""° a nudge, or a joint's offset, may reach either way (`servo_guide.LIMIT`)."""


def _calibrate_servos(fields: dict[str, Any]) -> dict[str, Any]:
    """`action`, with `degrees` for `nudge` and `offset` and `as_expected` for `confirm`."""
    _only(fields, ("action", "degrees", "as_expected"), "calibrate_servos")
    action = fields.get("action")
    if action not in SERVO_ACTIONS:
        raise ProtocolError(
            "bad_field",
            f"action must be one of {', '.join(SERVO_ACTIONS)}; got {action!r}",
            "action",
        )
    checked: dict[str, Any] = {"action": action}
    if action in ("nudge", "offset"):
        if "degrees" not in fields:
            raise ProtocolError("bad_field", f"{action} takes degrees (a number)", "degrees")
        checked["degrees"] = _number(fields, "degrees", -SERVO_DEGREES, SERVO_DEGREES, 0.0)
    elif "degrees" in fields:
        raise ProtocolError("bad_field", "only nudge and offset take degrees", "degrees")
    if action == "confirm":
        answer = fields.get("as_expected")
        if not isinstance(answer, bool):
            raise ProtocolError(
                "bad_field",
                "confirm takes as_expected: true if the test move went the way the guide "
                "said, false to reverse the joint's direction",
                "as_expected",
            )
        checked["as_expected"] = answer
    elif "as_expected" in fields:
        raise ProtocolError("bad_field", "only confirm takes as_expected", "as_expected")
    return checked


_VALIDATORS = {
    "hello": _hello,
    "set_gait": _set_gait,
    "set_command": _set_command,
    "get_state": _nothing("get_state"),
    "subscribe": _subscribe,
    "save_gait": _named("save_gait"),
    "load_gait": _named("load_gait"),
    "list_gaits": _nothing("list_gaits"),
    "stop": _nothing("stop"),
    "reset": _nothing("reset"),
    "set_calibration": _set_calibration,
    "get_calibration": _nothing("get_calibration"),
    "get_step_limits": _nothing("get_step_limits"),
    "start_recording": _named("start_recording", required=False),
    "stop_recording": _nothing("stop_recording"),
    "play_motion": _play_motion,
    "stop_motion": _nothing("stop_motion"),
    "list_motions": _nothing("list_motions"),
    "calibrate_servos": _calibrate_servos,
}


def gait_error(error: GaitError) -> ProtocolError:
    """A rejected gait change as a protocol error naming the first offending field."""
    return ProtocolError("invalid_gait", str(error), error.field or "gait")
