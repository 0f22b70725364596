"""The recordings' command: re-simulate one and say how far the body strays from it.

    quadgait replay --physics run.mcap          re-simulate the recorded targets

`--physics` stands the robot in the first recorded pose, writes the recorded joint targets
frame by frame into a MuJoCo robot built from the recorded model settings (robot, physics time
step, floor friction, variation), and compares its torso path with the recorded one. A frame
the recorder dropped holds the targets before it. A recording that began mid-walk starts
from a standing robot: its path is aligned at the start (position and heading), and departs
more. (Opening a recording in the studio, `quadgait replay run.mcap`, is not there yet.)
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from quadgait import record, robots
from quadgait.posture import yaw_roll_pitch


def add_replay(commands: argparse._SubParsersAction) -> None:
    replay = commands.add_parser(
        "replay", help="re-simulate an MCAP recording (--physics) and compare the torso's path"
    )
    replay.add_argument("recording", help="a quadgait MCAP recording (quadgait walk --record)")
    replay.add_argument(
        "--physics",
        action="store_true",
        help="re-simulate the recorded joint targets with the recorded model settings",
    )
    replay.add_argument(
        "--allow-truncated",
        action="store_true",
        help="read a recording whose recorder was stopped, up to its last complete chunk",
    )
    replay.add_argument("--json", action="store_true", help="print one JSON object")
    replay.set_defaults(run=_replay)


def _replay(arguments: argparse.Namespace) -> None:
    if not arguments.physics:
        raise ValueError(
            "the studio's replay of a recording is not there yet; "
            "`quadgait replay --physics RECORDING` re-simulates it"
        )
    run = record.read(arguments.recording, allow_truncated=arguments.allow_truncated)
    report = physics_replay(run)
    if arguments.json:
        print(json.dumps(report))
        return
    print(
        f"{arguments.recording}: {report['frames']} frames ({report['seconds']:.2f} s) of "
        f"{report['robot']}, physics step {report['timestep']} s, "
        f"floor friction {report['floor_friction']}"
    )
    if report["missing_frames"]:
        print(f"{report['missing_frames']} frames missing (dropped): their targets held")
    print(
        f"torso path departs from the recorded one by at most {report['max_departure']:.3g} m, "
        f"{report['final_departure']:.3g} m at the end"
    )


def physics_replay(run: record.RecordedRun) -> dict:
    """Re-simulate a recording; the torso path's departure from the recorded one (m)."""
    from quadgait.sim import run as sim_run
    from quadgait.sim.recording import variation_from

    settings = run.settings
    robot = robots.load(settings["robot"])
    variation = variation_from(settings.get("variation"))
    if settings.get("timestep") is not None:
        variation = dataclasses.replace(variation, timestep=float(settings["timestep"]))
    if settings.get("floor_friction") is not None and variation.floor_friction is None:
        variation = dataclasses.replace(variation, floor_friction=float(settings["floor_friction"]))
    if len(run) < 2 or not np.isfinite(run.targets).all():
        raise ValueError(f"{run.path}: no joint targets to replay")
    if not np.isfinite(run.torso).all():
        raise ValueError(f"{run.path}: no torso path to compare with (a backend without one)")
    # One row per motion frame; a dropped frame holds the targets before it.
    numbers = run.frame_index - run.frame_index[0]
    rows = np.searchsorted(numbers, np.arange(numbers[-1] + 1), side="right") - 1
    replayed = sim_run.replay(robot, run.targets[rows], variation, float(settings["frame"]))
    replayed = _aligned(replayed[numbers], run.torso[0])
    distance = np.linalg.norm(replayed[:, :3] - run.torso[:, :3], axis=1)
    return {
        "recording": run.path,
        "robot": robot.name,
        "frames": len(run),
        "missing_frames": int(numbers[-1] + 1 - len(run)),
        "seconds": float(run.time[-1] - run.time[0]),
        "timestep": variation.timestep,
        "floor_friction": variation.floor_friction or robot.paw_friction,
        "max_departure": float(distance.max()),
        "final_departure": float(distance[-1]),
    }


def _aligned(path: np.ndarray, start: np.ndarray) -> np.ndarray:
    """A torso path (T, 7) moved on the floor (x, y and heading) to begin where `start` does."""
    yaw_path = float(yaw_roll_pitch(path[0, 3:7])[0])
    yaw_start = float(yaw_roll_pitch(start[3:7])[0])
    turn = yaw_start - yaw_path
    if abs(turn) < 1e-12 and np.allclose(path[0, :2], start[:2], atol=1e-12):
        return path
    cos, sin = np.cos(turn), np.sin(turn)
    moved = path.copy()
    xy = path[:, :2] - path[0, :2]
    moved[:, 0] = start[0] + cos * xy[:, 0] - sin * xy[:, 1]
    moved[:, 1] = start[1] + sin * xy[:, 0] + cos * xy[:, 1]
    # The heading turned about z: q' = (cos t/2, 0, 0, sin t/2) · q.
    c, s = np.cos(turn / 2), np.sin(turn / 2)
    w, x, y, z = (path[:, 3 + i] for i in range(4))
    moved[:, 3:7] = np.stack((c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w), -1)
    return moved
