"""The recordings' command: watch one in the studio, or re-simulate it and say how far the
body strays from it.

    quadgait replay run.mcap                    the studio on the recording, with a scrubber
    quadgait replay --physics run.mcap          re-simulate the recorded targets

The first serves the studio (`quadgait.studio`) on the recording instead of a robot: the 3D
view, paw traces, live plots and figures at any moment, a time scrubber (play, pause, one
frame back or forward, speed), the gait in force in the controls, read only. No robot starts.

`--physics` stands the robot in the first recorded pose, writes the recorded joint targets
frame by frame into a MuJoCo robot built from the recorded model settings (robot, physics time
step, floor friction, variation), and compares its torso path with the recorded one. A frame
the recorder dropped holds the targets before it. A recording that began mid-walk starts
from a standing robot: its path is aligned at the start (position and heading), and departs
more.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from quadgait import record, robots, stopping
from quadgait.cli.options import page_options, page_secret
from quadgait.posture import yaw_roll_pitch


def add_replay(commands: argparse._SubParsersAction) -> None:
    replay = commands.add_parser(
        "replay",
        help="open an MCAP recording in the studio, or re-simulate it (--physics)",
        description="Without --physics: serve the studio on the recording (no robot runs) and "
        "print its URL; scrub through it with the time slider, play, pause, step one frame, "
        "choose the speed; the controls show the gait in force, read only. With --physics: "
        "re-simulate the recorded joint targets and report how far the torso's path departs "
        "from the recorded one.",
    )
    replay.add_argument(
        "recording",
        help="a quadgait MCAP recording (quadgait walk --record, quadgait robot --record, "
        "the studio's Record button)",
    )
    replay.add_argument(
        "--physics",
        action="store_true",
        help="re-simulate the recorded joint targets with the recorded model settings",
    )
    page_options(replay, "studio: ")
    replay.add_argument(
        "--allow-truncated",
        action="store_true",
        help="read a recording whose recorder was stopped, up to its last complete chunk",
    )
    replay.add_argument("--json", action="store_true", help="print one JSON object")
    replay.set_defaults(run=_replay)


def _replay(arguments: argparse.Namespace) -> int | None:
    run = record.read(arguments.recording, allow_truncated=arguments.allow_truncated)
    if not arguments.physics:
        if arguments.json:
            raise ValueError("--json goes with --physics (the studio prints its URL)")
        studio_replay(run, arguments.port, arguments.host, page_secret(arguments), arguments.light)
        return 0  # stopped by Ctrl-C or SIGTERM: a server's ordinary end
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


def studio_replay(
    run: record.RecordedRun,
    port: int = 8080,
    host: str = "127.0.0.1",
    secret: str | None = None,
    light: str = "full",
) -> None:
    """`quadgait replay RUN.mcap`: the studio on a recording until Ctrl-C. Beyond loopback the
    page asks for `secret` (by default a new one), as the studio's does; `light`: how its 3D
    view is lit (`scene.LIGHTS`)."""
    from quadgait.studio.app import Studio
    from quadgait.studio.gate import secret_note
    from quadgait.studio.launch import ensure_free
    from quadgait.studio.replay import ReplaySession

    ensure_free(host, port, "--port")
    studio = Studio(host=host, port=port, session=ReplaySession(run), secret=secret, light=light)
    try:
        print(
            f"quadgait replay: {run.path} ({len(run)} frames, {run.time[-1] - run.time[0]:.2f} s)"
            f" — open {studio.url} in a browser (Ctrl-C stops)",
            flush=True,
        )
        if studio.secret is not None:
            print(secret_note(studio.host, secret is None), flush=True)
        while not stopping.wait(1.0):  # Ctrl-C or SIGTERM: stop
            pass
    finally:
        studio.close()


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
