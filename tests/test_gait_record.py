"""The measured record behind `gait list`: what the physics said of each shipped gait."""

from __future__ import annotations

import json

import pytest

from quadgait import gait_record, robots
from quadgait.cli import main


@pytest.fixture(scope="module")
def ers210():
    return robots.load("ers210")


def record_of(ers210, **gaits) -> dict:
    return {
        "ers210": {
            "date": "2026-12-20",
            "command": "quadgait walk ...",
            "figures": gait_record.servo_figures(ers210),
            "gaits": gaits,
        }
    }


def one(command: float, speed: float, upright: bool = True) -> dict:
    return {"command": command, "speed": speed, "upright": upright}


def test_a_gait_walks_when_every_direction_holds_upright_and_makes_its_command(ers210):
    record = record_of(ers210, fine={"forward": one(0.2, 0.19), "turn": one(1.0, 0.85)})
    verdict = gait_record.verdict(ers210, "fine", record)
    assert verdict.walks is True
    assert verdict.said.startswith("walks") and "forward 0.190 of 0.200 m/s (95%)" in verdict.said


@pytest.mark.parametrize(
    ("entry", "why"),
    [
        ({"forward": one(0.2, 0.10)}, "50%"),  # half its command
        ({"forward": one(0.2, 0.19, upright=False)}, "falls or tips"),
    ],
)
def test_the_physics_says_no_to_a_slow_or_falling_gait(ers210, entry, why):
    verdict = gait_record.verdict(ers210, "slow", record_of(ers210, slow=entry))
    assert verdict.walks is False and "the physics says no" in verdict.said and why in verdict.said


def test_a_gait_that_drifts_at_a_zero_command_does_not_walk(ers210):
    still = {"seconds": 60.0, "moved": 0.0004, "upright": True}
    drifting = {"seconds": 60.0, "moved": 0.0213, "upright": True}
    record = record_of(
        ers210,
        still={"forward": one(0.2, 0.19), "stand": still},
        drifting={"forward": one(0.2, 0.19), "stand": drifting},
    )
    verdict = gait_record.verdict(ers210, "still", record)
    assert verdict.walks is True and "stands still (moved 0.4 mm in 60 s)" in verdict.said
    verdict = gait_record.verdict(ers210, "drifting", record)
    assert verdict.walks is False and "does not stand still (moved 21.3 mm in 60 s)" in verdict.said


def test_a_record_on_other_servo_figures_is_stale_and_a_missing_one_says_so(ers210):
    record = record_of(ers210, fine={"forward": one(0.2, 0.19)})
    record["ers210"]["figures"] = {"servo": {"kp": 1.0}}
    assert gait_record.verdict(ers210, "fine", record).walks is None
    assert "stale" in gait_record.verdict(ers210, "fine", record).said
    assert "not measured" in gait_record.verdict(ers210, "other", record).said


def test_a_record_round_trips_atomically_and_a_broken_one_is_a_clear_error(tmp_path, ers210):
    path = tmp_path / "measured.json"
    record = record_of(ers210, fine={"forward": one(0.2, 0.19)})
    gait_record.save(record, path)
    assert gait_record.load(path) == record
    path.write_text("{broken")
    with pytest.raises(ValueError, match="not a gait record"):
        gait_record.load(path)


def test_gait_list_reports_the_record_beside_the_computed_verdict(capsys):
    assert main(["gait", "list", "--robot", "ers210", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    for entry in listing.values():
        for robot, ok in entry["walkable"].items():
            if ok:  # every gait the robot can take has the physics' word (or says it has none)
                assert entry["physics"][robot]["said"]
