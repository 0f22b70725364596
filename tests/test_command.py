"""The walk command: one table of bounds and one check, shared by every way a command comes in."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from quadgait import gait, robots
from quadgait.command import COMMAND_BOUNDS, DIRECTIONS, Command, CommandError, unit_command
from quadgait.engine import Engine
from quadgait.link import protocol


def test_the_papers_signs_map_to_rep_103():
    command = Command.from_paper(forward=0.2, right=0.1, turn_right=0.5)
    assert (command.vx, command.vy, command.wz) == (0.2, -0.1, -0.5)


@pytest.mark.parametrize(
    ("fields", "message"),
    [({"vx": float("nan")}, "vx"), ({"wz": 1e9}, "wz"), ({"vy": "fast"}, "vy must be a number")],
)
def test_bad_commands_are_rejected_naming_the_field(fields, message):
    with pytest.raises(CommandError, match=message) as caught:
        Command(**fields)
    assert caught.value.field == next(iter(fields))


def test_every_bound_has_a_unit_and_the_command_its_fields():
    assert list(COMMAND_BOUNDS) == ["vx", "vy", "wz"]
    assert [bound.unit for bound in COMMAND_BOUNDS.values()] == ["m/s", "m/s", "rad/s"]
    assert all(bound.limit > 0 for bound in COMMAND_BOUNDS.values())


@pytest.mark.parametrize("field", list(COMMAND_BOUNDS))
def test_the_command_the_engine_and_the_protocol_refuse_a_field_with_one_message(field):
    value = COMMAND_BOUNDS[field].limit * 1.5
    with pytest.raises(CommandError) as by_command:
        Command(**{field: value})
    engine = Engine(robots.load("ers210"), gait.preset("trot"))
    array = np.zeros(3)
    array[list(COMMAND_BOUNDS).index(field)] = value
    with pytest.raises(CommandError) as by_engine:
        engine.step(array)
    line = (json.dumps({"type": "set_command", field: value}) + "\n").encode()
    with pytest.raises(protocol.ProtocolError) as by_protocol:
        protocol.decode(line)
    message = str(by_command.value)
    assert str(by_engine.value) == f"command 0: {message}"
    assert by_protocol.value.message == message and by_protocol.value.code == "out_of_range"
    assert by_command.value.field == by_engine.value.field == by_protocol.value.field == field


def test_the_commands_at_the_bounds_are_accepted():
    limits = [bound.limit for bound in COMMAND_BOUNDS.values()]
    Command(*limits)
    Command(*(-limit for limit in limits))


def test_every_studio_drive_slider_lies_inside_the_command_bounds():
    from quadgait.studio.controls import COMMAND_RANGES  # here: it loads the whole studio

    assert set(COMMAND_RANGES) == set(COMMAND_BOUNDS)
    for field, (low, high, step) in COMMAND_RANGES.items():
        limit = COMMAND_BOUNDS[field].limit
        assert -limit <= low < high <= limit, field
        assert 0 < step <= high - low


def test_named_directions_are_unit_commands_and_an_unknown_name_lists_the_choices():
    for name, unit in DIRECTIONS.items():
        assert unit_command(name) == unit
        assert sorted(abs(part) for part in unit) == [0.0, 0.0, 1.0], name
    assert unit_command((0.0, 1.0, 0.0)) == (0.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="choose from forward"):
        unit_command("upward")


def test_the_command_module_loads_without_numpy_for_the_protocol_client():
    code = "import sys, quadgait.command; print('numpy' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
