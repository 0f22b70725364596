"""What did the physics say of each shipped gait? The measured record behind `gait list`.

Whether a robot can walk a gait is two questions. The robot's ranges, reach and joint speed
limits say whether it can take the gait at all (`feasibility.walkable`: computed, tens of ms).
Whether its body then goes where the command says is for the physics to answer, and that takes
minutes: `bench/bench_gaits.py` walks every shipped gait each robot can take, at its largest
command in each direction, under the robust set of conditions (`quadgait.sim.conditions`), and
writes the worst of each here (`gaits/measured.json`) with its date, command and the servo
figures it ran on. `gait list` reads it: a gait whose body makes under `TRACKING` of its
command, that falls, or that does not stand still at a zero command, is listed with what the
physics said.

A record made on other servo figures than the robot file's now is reported as stale, never
passed off as today's.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from quadgait.files import write_atomically
from quadgait.robots import Robot

PATH = Path(__file__).resolve().parent / "gaits" / "measured.json"
"""The shipped record (package data)."""
TRACKING = 0.8
"""A gait walks when, under every condition of the robust set, its body stays upright and makes
at least this share of its command (a command means what it says)."""
STILL = 0.005
"""...and when at a zero command its body moves less than this, m, in the record's time (60 s):
it stands still."""


def servo_figures(robot: Robot) -> dict:
    """What a measurement depends on of the robot file: its servos and masses, as JSON."""
    joints = [joint for leg in robot.legs.values() for joint in leg.joints]
    return {
        "servo": robot.servo.model_dump(mode="json"),
        "max_torque": sorted({joint.max_torque for joint in joints}),
        "no_load_speed": sorted({joint.no_load_speed for joint in joints}),
        "mass": round(robot.total_mass, 6),
    }


@dataclass(frozen=True)
class Verdict:
    """What the record says of one gait on one robot: whether it walks, in words."""

    walks: bool | None  # None: no record (or a stale one)
    said: str


def verdict(robot: Robot, gait: str, record: dict | None = None) -> Verdict:
    """The record's verdict on `gait` (a shipped gait's name) for `robot`."""
    record = load() if record is None else record
    entry = record.get(robot.name, {}).get("gaits", {}).get(gait)
    if entry is None:
        return Verdict(None, "not measured (bench/bench_gaits.py)")
    if record[robot.name].get("figures") != servo_figures(robot):
        return Verdict(None, f"measured {record[robot.name]['date']} on other servo figures: stale")
    parts, walks = [], True
    for direction, one in entry.items():
        if direction == "stand":
            still = one["upright"] and one["moved"] < STILL
            walks &= still
            moved = f"moved {one['moved'] * 1e3:.1f} mm in {one['seconds']:g} s"
            parts.append(f"{'stands still' if still else 'does not stand still'} ({moved})")
            continue
        unit = "rad/s" if direction == "turn" else "m/s"
        share = one["speed"] / one["command"] if one["command"] else 0.0
        fine = one["upright"] and share >= TRACKING
        walks &= fine
        state = "" if one["upright"] else ", falls or tips"
        parts.append(
            f"{direction} {one['speed']:.3f} of {one['command']:.3f} {unit} ({share:.0%}{state})"
        )
    head = "walks" if walks else f"the physics says no (under {TRACKING:.0%} or not upright)"
    return Verdict(walks, f"{head}: " + ", ".join(parts))


def load(path: Path = PATH) -> dict:
    """The record: {robot: {"date", "command", "figures", "gaits": {gait: {direction: {...}}}}}
    (empty where there is none)."""
    if not path.exists():
        return {}
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not a gait record ({error})") from error


def save(record: dict, path: Path = PATH) -> None:
    write_atomically(path, json.dumps(record, indent=1, sort_keys=True) + "\n")
