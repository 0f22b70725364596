"""The fixed motions' commands: list the shipped motions, play one on the simulated robot.

    quadgait motion list --robot ers210              the shipped motions and how long each is
    quadgait motion play sit --json                  what the simulated body did
    quadgait motion play get-up-from-side --lying side --video up.mp4

`play` stands the simulated robot in its default gait's standing pose (as `quadgait walk`
does) or, with `--lying side|back`, drops it on its right side or its back and lets it come
to rest; then the motion plays from wherever the joints are, through the servo limits
(`quadgait.motion`), and the last pose is held for `--hold` seconds before the body is
measured. A motion that would need a joint faster than its recommended speed is played slower,
and the command says which joint and by how much.

MuJoCo is imported by `play` only, so `list` starts quickly.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from quadgait import gait as gait_module
from quadgait import motion as motion_module
from quadgait import robots
from quadgait.cli.options import robot_option
from quadgait.robots import Robot

LYING = {"side": (0.0, np.pi / 2), "back": (0.0, np.pi), "front": (np.radians(75.0), 0.0)}
"""How `--lying` lays the simulated robot down: its pitch and roll, rad (REP-103: roll +π/2 is
on its right side; pitch +75° nose down, where a fall forward leaves it, on its head)."""
_LYING_WORDS = {"side": "its right side", "back": "its back", "front": "its head, nose down"}
DROP_HEIGHT = 0.16
"""The torso's height, m, from which a lying robot is dropped onto the floor."""
SETTLE = 1.0
"""Seconds a dropped robot is left to come to rest before the motion starts."""


def add_motion(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "motion", help="fixed motions (stand, sit, lie, get up, kick, wave): list or play them"
    )
    actions = parser.add_subparsers(title="actions", metavar="ACTION")
    listing = actions.add_parser("list", help="the motions shipped for a robot")
    robot_option(listing)
    listing.add_argument("--json", action="store_true", help="print one JSON object")
    listing.set_defaults(run=_list)
    play = actions.add_parser(
        "play", help="play a motion on the simulated robot (MuJoCo) and measure its body"
    )
    play.add_argument("motion", help="a shipped motion's name (motion list) or a motion file")
    robot_option(play)
    play.add_argument(
        "--lying",
        choices=tuple(LYING),
        help="start fallen: on the right side, on the back or nose down on its head, dropped and "
        "come to rest",
    )
    play.add_argument(
        "--hold", type=float, default=1.0, help="seconds the last pose is held before measuring"
    )
    play.add_argument("--json", action="store_true", help="print one JSON object")
    play.add_argument(
        "--video", help="render the run offscreen: .mp4 (needs imageio-ffmpeg), .gif, or a folder"
    )
    play.set_defaults(run=_play)
    parser.set_defaults(run=lambda _: parser.print_help())


def _list(arguments: argparse.Namespace) -> None:
    robot = robots.load(arguments.robot)
    found = [motion_module.load(path, robot) for path in motion_module.motion_files(robot.name)]
    if arguments.json:
        rows = [
            {
                "name": m.name,
                "seconds": m.duration,
                "poses": len(m.poses),
                "description": m.description,
            }
            for m in found
        ]
        print(json.dumps({"robot": robot.name, "motions": rows}))
        return
    if not found:
        print(f"no motions are shipped for {robot.name} (give a motion file to `motion play`)")
        return
    print(f"motions shipped for {robot.title}:")
    for m in found:
        poses = f"{len(m.poses):2d} key pose{'s' if len(m.poses) != 1 else ' '}"
        print(f"  {m.name:18s} {m.duration:5.2f} s  {poses}  {m.description}")


def simulate(
    robot: Robot,
    motion: motion_module.Motion,
    lying: str | None = None,
    hold: float = 1.0,
    record: bool = False,
):
    """Play a motion on one simulated robot; (MotionResult, Played, Recording or None).

    The robot stands in its default gait's standing pose, or lies (`lying`: "side" or "back":
    dropped from `DROP_HEIGHT` in that pose and left `SETTLE` s to come to rest). The standing
    height the result is judged against is the one of that standing pose.
    """
    from quadgait.sim.backend import SimulatedBackend

    gait = gait_module.resolve(robot.default_gait, robot)
    standing = motion_module.standing_pose(robot, gait)
    backend = SimulatedBackend(robot)
    backend.start(standing)
    standing_height = float(backend.body.stand_height[0])
    if lying is not None:
        lay_down(backend, lying, standing)
    start = backend.read()
    player = motion_module.MotionPlayer(robot, motion, start.joints)
    played = motion_module.play(backend, player, hold)
    result = motion_module.measure_played(robot, player, played, standing_height, start.joints)
    recording = None
    if record:
        from quadgait.sim.recording import Recording

        torso = np.array([start.torso] + [state.torso for state in played.states])
        joints = np.array([start.joints] + [state.joints for state in played.states])
        targets = np.vstack((start.joints[None], played.targets))
        times = np.r_[0.0, played.times]
        recording = Recording(times, torso, joints, targets)
    return result, played, recording


def lay_down(backend, how: str, pose: np.ndarray) -> None:
    """Drop a simulated robot (a `SimulatedBackend`) in `pose` rolled onto its right side or its
    back, or pitched nose down (`LYING`), from `DROP_HEIGHT`, its servos holding the pose, and
    let it come to rest."""
    from quadgait.posture import quaternion

    backend.reset(pose)
    body = backend.body
    body.torso[0, :3] = (0.0, 0.0, DROP_HEIGHT)  # a view of the body's state: moves the body
    body.torso[0, 3:] = quaternion(0.0, *LYING[how])
    body.batch.forward([0])
    for _ in range(round(SETTLE / body.frame)):
        backend.write(pose)
        backend.advance()


def _play(arguments: argparse.Namespace) -> None:
    robot = robots.load(arguments.robot)
    motion = motion_module.resolve(arguments.motion, robot)
    if not 0 <= arguments.hold <= 60:
        raise ValueError(f"--hold must be within 0…60 s, got {arguments.hold:g}")
    result, _, recording = simulate(
        robot, motion, arguments.lying, arguments.hold, record=bool(arguments.video)
    )
    data = {"robot": robot.name, "lying": arguments.lying, **result.as_dict()}
    if recording is not None:
        from quadgait.sim.render import render

        data["video_frames"] = render(robot, recording, arguments.video)
        data["video"] = arguments.video
    if arguments.json:
        print(json.dumps(data))
        return
    for stretch in result.stretches:
        print(f"slower than the file: {_describe(stretch)}", file=sys.stderr)
    start = f" from lying on {_LYING_WORDS[arguments.lying]}" if arguments.lying else ""
    print(f"{robot.title}, motion {motion.name!r}{start}")
    print(f"played {result.seconds:.2f} s, held {result.held:.2f} s")
    roll, pitch = np.degrees(result.roll), np.degrees(result.pitch)
    print(
        f"at the end: {'standing' if result.standing else 'not standing'}, roll {roll:.1f}°, "
        f"pitch {pitch:.1f}°, torso {result.height * 1000:.0f} mm up (stands at "
        f"{result.standing_height * 1000:.0f} mm), paws bearing load: "
        + ", ".join(leg for leg, on in zip(robots.LEG_NAMES, result.paws_loaded, strict=True) if on)
    )
    print("joint speed, rad/s: peak of the targets sent, peak measured in the physics, and the")
    print("  recommended max_speed the targets keep to")
    print(f"{'joint':12s} {'targets':>8s} {'measured':>9s} {'limit':>6s}")
    for index, name in enumerate(result.joints):
        print(
            f"{name:12s} {result.target_peak_speed[index]:8.3f} "
            f"{result.measured_peak_speed[index]:9.3f} {result.speed_limit[index]:6.3f}"
        )
    if "video" in data:
        print(f"wrote {data['video']}")


def _describe(stretch: dict) -> str:
    return motion_module.Stretch(
        **{key: value for key, value in stretch.items() if key != "factor"}
    ).describe()
