"""The live-tuning protocol's codec: every line gets a request or a clear error, never a crash."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadgait import gait
from quadgait.link import protocol


def line(message) -> bytes:
    return (json.dumps(message) + "\n").encode()


def test_a_command_request_decodes_with_defaults():
    request = protocol.decode(line({"type": "set_command", "id": 7, "vx": 0.1}))
    assert request == protocol.Request("set_command", 7, {"vx": 0.1, "vy": 0.0, "wz": 0.0})


@pytest.mark.parametrize(
    ("message", "code", "field"),
    [
        ({"type": "fly"}, "unknown_type", "type"),
        ({"id": 1}, "unknown_type", "type"),
        ({"type": "set_command", "vx": "fast"}, "bad_field", "vx"),
        ({"type": "set_command", "vx": 99}, "out_of_range", "vx"),
        ({"type": "set_command", "speed": 1}, "bad_field", "speed"),
        ({"type": "subscribe", "rate": 1000}, "out_of_range", "rate"),
        ({"type": "save_gait", "name": "../etc/passwd"}, "bad_field", "name"),
        ({"type": "set_gait", "gait": []}, "bad_field", "gait"),
        ({"type": "set_calibration", "calibration": [1, 2]}, "bad_field", "calibration"),
        ({"type": "set_calibration", "matrix": {}}, "bad_field", "matrix"),
        ({"type": "hello", "version": 2}, "unsupported_version", "version"),
        ({"type": "get_state", "id": {"a": 1}}, "bad_field", "id"),
        ({"type": "get_step_limits", "gait": "trot"}, "bad_field", "gait"),
    ],
)
def test_bad_requests_name_the_field(message, code, field):
    with pytest.raises(protocol.ProtocolError) as caught:
        protocol.decode(line(message))
    assert caught.value.code == code
    assert caught.value.field == field


def test_the_step_limits_are_asked_for_with_no_fields():
    request = protocol.decode(line({"type": "get_step_limits", "id": 3}))
    assert request == protocol.Request("get_step_limits", 3, {})


def test_the_error_reply_echoes_the_request_id():
    with pytest.raises(protocol.ProtocolError) as caught:
        protocol.decode(line({"type": "set_command", "id": "a1", "wz": 1e6}))
    reply = protocol.failure(caught.value)
    assert reply["id"] == "a1" and reply["ok"] is False
    assert reply["error"]["field"] == "wz"


@pytest.mark.parametrize(
    ("raw", "code"),
    [
        (b"{not json}\n", "bad_json"),
        (b"\xff\xfe\n", "bad_encoding"),
        (b"[1, 2]\n", "not_an_object"),
        (b'{"type": "set_command", "vx": NaN}\n', "bad_json"),
        (b"x" * (protocol.MAX_LINE + 1), "line_too_long"),
        (b"[" * 60000, "bad_json"),
    ],
)
def test_malformed_lines_are_refused_with_a_code(raw, code):
    with pytest.raises(protocol.ProtocolError) as caught:
        protocol.decode(raw)
    assert caught.value.code == code


def test_encode_writes_one_line_and_refuses_nan():
    assert protocol.encode(protocol.telemetry(frame=3)) == b'{"type":"telemetry","frame":3}\n'
    with pytest.raises(ValueError):
        protocol.encode({"x": float("nan")})


def test_a_rejected_gait_change_names_the_first_field():
    with pytest.raises(gait.GaitError) as caught:
        gait.preset("trot").replace(beta=1.5)
    error = protocol.gait_error(caught.value)
    assert error.code == "invalid_gait"
    assert error.field == "power_ratio"


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=2000))
def test_decoding_any_bytes_gives_a_request_or_a_protocol_error(raw):
    try:
        request = protocol.decode(raw)
    except protocol.ProtocolError as error:
        assert error.code and error.message
    else:
        assert request.type in protocol.TYPES


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=20),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4)
    ),
    max_leaves=20,
)


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(protocol.TYPES),
    st.dictionaries(
        st.sampled_from(["vx", "vy", "wz", "rate", "name", "gait", "version", "token", "x"]),
        json_values,
        max_size=4,
    ),
)
def test_decoding_any_json_request_gives_a_request_or_a_protocol_error(kind, fields):
    try:
        request = protocol.decode(line({"type": kind, "id": 1, **fields}))
    except protocol.ProtocolError as error:
        assert error.code in {"bad_field", "out_of_range", "unsupported_version"}
    else:
        assert request.type == kind
