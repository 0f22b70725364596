"""`quadgait motion list` and `quadgait motion play`: output, refusals, the body measured."""

import json

import pytest
import yaml

from quadgait import gait, motion, robots
from quadgait.cli import main


def run(capsys, *arguments: str) -> tuple[int, str, str]:
    status = main(list(arguments))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_motion_list_names_the_shipped_motions(capsys):
    status, out, _ = run(capsys, "motion", "list", "--robot", "ers210", "--json")
    assert status == 0
    listed = json.loads(out)
    names = {row["name"] for row in listed["motions"]}
    assert {"stand", "sit", "lie", "get-up-from-side", "get-up-from-back"} <= names
    assert all(row["seconds"] > 0 for row in listed["motions"])
    status, out, _ = run(capsys, "motion", "list")
    assert status == 0 and "kick-forward" in out
    assert " 1 key pose " in out and " 1 key poses" not in out  # `sit`, `lie`: one key pose


def test_play_reports_the_body_as_one_json_object(capsys):
    status, out, _ = run(capsys, "motion", "play", "stand", "--hold", "0.3", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["standing"] is True and data["motion"] == "stand"
    assert abs(data["roll"]) < 0.1 and abs(data["pitch"]) < 0.2
    assert data["seconds"] > 0
    assert len(data["joints"]) == len(data["target_peak_speed"]) == len(data["speed_limit"]) == 12
    assert all(
        speed <= limit + 1e-9
        for speed, limit in zip(data["target_peak_speed"], data["speed_limit"], strict=True)
    )


def test_play_from_lying_on_the_back_gets_up(capsys):
    status, out, _ = run(
        capsys, "motion", "play", "get-up-from-back", "--lying", "back", "--hold", "0.5", "--json"
    )
    assert status == 0
    data = json.loads(out)
    assert data["lying"] == "back" and data["standing"] is True


def test_an_unknown_motion_is_one_message_and_status_2(capsys):
    status, out, err = run(capsys, "motion", "play", "backflip")
    assert status == 2 and out == ""
    assert err.startswith("quadgait: error: unknown motion 'backflip'") and "Traceback" not in err


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda data: data["poses"][0]["joints"].update(fl_knee=9.0), "poses.0.joints.fl_knee"),
        (lambda data: data["poses"][0].update(time=0.0), "poses.0.time"),
        (lambda data: data.update(robot="go1"), "for go1, not ers210"),
    ],
)
def test_a_bad_motion_file_names_the_field(capsys, tmp_path, change, named):
    data = {
        "name": "bad",
        "robot": "ers210",
        "poses": [{"time": 1.0, "joints": {}}],
    }
    robot = robots.load("ers210")
    pose = motion.standing_pose(robot, gait.resolve(robot.default_gait, robot))
    data["poses"][0]["joints"] = dict(zip(robot.joint_names, pose.tolist(), strict=True))
    change(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    status, out, err = run(capsys, "motion", "play", str(path))
    assert status == 2 and out == ""
    assert named in err and str(path) in err
    assert len(err.strip().splitlines()) <= 3
