"""Fixed motions over the robot link (loopback): list_motions, play_motion by name or content,
its progress in telemetry, stop_motion, walk commands refused while one plays, refusals that
name the field and leave the robot as it was, and getting up after a fall without a reset."""

from __future__ import annotations

import numpy as np
import pytest

from quadgait import motion
from quadgait.link import RobotError
from test_link import ERS210, RunningRobot, connect, until


@pytest.fixture
def robot(tmp_path):
    running = RunningRobot(tmp_path)
    yield running
    running.close()


def motion_of(client) -> dict | None:
    return client.get_state()["motion"]


def test_list_motions_names_the_shipped_motions(robot):
    with connect(robot.port) as client:
        listed = client.list_motions()["motions"]
    assert {entry["name"] for entry in listed} == set(motion.shipped("ers210"))
    sit = next(entry for entry in listed if entry["name"] == "sit")
    assert sit["seconds"] == motion.resolve("sit", ERS210).duration and sit["poses"] >= 1


def test_a_motion_plays_with_its_progress_in_telemetry_and_refuses_walk_commands(robot):
    with connect(robot.port) as client:
        client.set_command(vx=0.1)
        reply = client.play_motion("sit")
        assert reply["motion"] == "sit" and reply["phase"] in ("handing_over", "playing")
        with pytest.raises(RobotError) as caught:
            client.set_command(vx=0.05)
        assert caught.value.code == "motion_playing" and "sit" in caught.value.message
        client.subscribe(50)
        seen: list[dict] = []
        for message in client.telemetry(timeout=60):
            if message["motion"] is not None:
                seen.append(message["motion"])
            if seen and seen[-1]["done"]:
                break
        assert seen[-1] == {**seen[-1], "name": "sit", "phase": "holding", "progress": 1.0}
        progress = [entry["progress"] for entry in seen if entry["phase"] == "playing"]
        assert progress and progress == sorted(progress) and progress[0] < 0.5
        state = client.get_state()
        assert state["command"] == [0.0, 0.0, 0.0]  # the walk command ended with the hand-over
        sitting = motion.key_angles(motion.resolve("sit", ERS210), ERS210)[-1]
        assert np.allclose(state["targets"], sitting, atol=1e-5)
        # Done: the next command stands the robot up in its gait's pose, then it walks.
        client.set_command(vx=0.1)
        assert motion_of(client)["phase"] == "standing"
        until(lambda: motion_of(client) is None, "back to walking")
        state = client.get_state()
        assert state["command"] == [0.1, 0.0, 0.0] and not state["fallen"]


def test_a_motion_files_content_plays_and_stop_motion_goes_back_to_standing(robot):
    standing = motion.standing_pose(ERS210, robot.controller.engine.gait)
    lowered = standing.copy()
    lowered[[2, 5, 8, 11]] += 0.3  # knees bent a little more
    content = {
        "name": "crouch",
        "robot": "ers210",
        "poses": [
            {"time": 2.0, "joints": dict(zip(ERS210.joint_names, lowered.tolist(), strict=True))},
            {"time": 30.0, "joints": dict(zip(ERS210.joint_names, lowered.tolist(), strict=True))},
        ],
    }
    with connect(robot.port) as client:
        assert client.play_motion(motion=content)["motion"] == "crouch"
        until(lambda: (motion_of(client) or {}).get("phase") == "playing", "the crouch plays")
        assert client.stop_motion()["stopped"] == "crouch"
        status = motion_of(client)
        assert status["phase"] == "standing" and status["done"] is False
        until(lambda: motion_of(client) is None, "standing again")
        assert np.allclose(client.get_state()["targets"], standing, atol=1e-5)
        assert client.stop_motion()["stopped"] is None
        client.set_command(vx=0.1)  # walks on the next command
        assert client.get_state()["command"] == [0.1, 0.0, 0.0]


@pytest.mark.parametrize(
    ("fields", "code", "field"),
    [
        ({"name": "moonwalk"}, "invalid_motion", "name"),
        ({"name": "../gaits/x"}, "bad_field", "name"),
        ({}, "bad_field", "name"),
        ({"name": "sit", "motion": {"robot": "ers210"}}, "bad_field", "name"),
        ({"motion": []}, "bad_field", "motion"),
        ({"motion": {"robot": "ers210", "poses": []}}, "invalid_motion", "motion.poses"),
        ({"motion": {"robot": "go1", "poses": [{"time": 1.0, "joints": {}}]}}, "invalid_motion",
         "motion.robot"),
    ],
)  # fmt: skip
def test_bad_motions_are_refused_naming_the_field_and_the_robot_walks_on(
    robot, fields, code, field
):
    with connect(robot.port) as client:
        client.set_command(vx=0.1)
        with pytest.raises(RobotError) as caught:
            client.request("play_motion", **fields)
        assert (caught.value.code, caught.value.field) == (code, field)
        state = client.get_state()
        assert state["motion"] is None and state["command"] == [0.1, 0.0, 0.0]


def test_a_joint_out_of_range_in_a_motion_is_named_with_its_key_pose(robot):
    bad = motion.standing_pose(ERS210, robot.controller.engine.gait)
    bad[2] = 3.0  # fl_knee past its range
    joints = dict(zip(ERS210.joint_names, bad.tolist(), strict=True))
    content = {"robot": "ers210", "poses": [{"time": 1.0, "joints": joints}]}
    with connect(robot.port) as client:
        with pytest.raises(RobotError) as caught:
            client.play_motion(motion=content)
        assert caught.value.code == "invalid_motion"
        assert caught.value.field == "motion.poses.0.joints.fl_knee"
        assert "-0.4712 to 2.5656 rad" in caught.value.message
        assert motion_of(client) is None


def test_a_fallen_robot_gets_up_by_itself_through_the_physics(robot):
    with connect(robot.port) as client:
        robot.controller.backend.body.torso[0, 3:7] = [0.7071, 0.7071, 0, 0]  # on its side
        until(lambda: client.get_state()["fallen"], "the fall reported")
        seen: set[str] = set()

        def stood() -> bool:
            state = client.get_state()
            if state["motion"] is not None:
                seen.add(state["motion"]["name"])
            return not state["fallen"] and state["motion"] is None

        until(stood, "up and walking again, without a reset")
        assert "get-up-from-side" in seen or "get-up-from-side (mirrored)" in seen
        assert client.get_state()["fallen"] is False
