"""The simulator's commands: walk the MuJoCo robot, render a kinematic preview, export a model.

    quadgait walk --gait trot --vx 0.1          what the simulated body really did
    quadgait preview --video p.mp4              the engine's targets rendered, no physics
    quadgait export mjcf -o ers210.xml          the robot's MuJoCo model

MuJoCo is imported by the command that needs it, so the other commands start quickly.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from quadgait import feasibility, robots
from quadgait import gait as gait_module
from quadgait.cli.options import command_options, gait_option, robot_option
from quadgait.command import Command
from quadgait.gait_arrays import GaitArrays
from quadgait.sim.conditions import ROBUST_CONDITIONS


def add_walk(commands: argparse._SubParsersAction) -> None:
    walk_parser = commands.add_parser(
        "walk", help="walk the simulated robot (MuJoCo) and report what its body did"
    )
    gait_option(walk_parser)
    robot_option(walk_parser)
    command_options(walk_parser)
    walk_parser.add_argument(
        "--max",
        choices=("forward", "backward", "sideways", "turn"),
        help="command the largest step the step limits allow in this direction "
        "(sideways: to the right, turn: clockwise, as the paper's positive signs)",
    )
    walk_parser.add_argument("--seconds", type=float, default=5.0, help="simulated time (5 s)")
    walk_parser.add_argument(
        "--settle", type=float, default=1.0, help="seconds left out of the measurement (1 s)"
    )
    walk_parser.add_argument(
        "--robust",
        action="store_true",
        help="walk under each condition of the robust set (time steps 2 and 1 ms, frictions "
        "0.6–1.2, uneven floors with ridges, steps and bumps 2–4 mm, servo gains ±30%%, "
        "latency ±1 frame: quadgait.sim.conditions); report the worst",
    )
    walk_parser.add_argument(
        "--floor",
        choices=("flat", "bumps", "ridges", "mixed"),
        default="flat",
        help="what the robot walks on (flat): bumps, ridges and steps, or both (a MuJoCo "
        "height field, a new one for each --seed)",
    )
    walk_parser.add_argument(
        "--floor-height",
        type=float,
        default=3.0,
        metavar="MM",
        help="the uneven floor's ridge and step height, or bump amplitude, mm (3)",
    )
    walk_parser.add_argument(
        "--seed", type=int, default=0, help="the uneven floors' seed (0), --floor or --robust"
    )
    walk_parser.add_argument("--timestep", type=float, default=0.002, help="physics step, s")
    walk_parser.add_argument("--friction", type=float, help="floor friction (robot file's)")
    walk_parser.add_argument(
        "--strength", type=float, default=1.0, help="scale every servo's torque limit"
    )
    walk_parser.add_argument(
        "--com-offset",
        type=float,
        nargs=3,
        default=(0.0, 0.0, 0.0),
        metavar=("X", "Y", "Z"),
        help="move the torso's centre of mass, m (body frame)",
    )
    walk_parser.add_argument("--extra-mass", type=float, default=0.0, help="add to the torso, kg")
    walk_parser.add_argument("--json", action="store_true", help="print one JSON object")
    walk_parser.add_argument(
        "--record",
        help="record the run: .mcap (every channel, for Foxglove and `quadgait replay`; see "
        "docs/recordings.md) or .npz (time, torso pose, joints, targets, for NumPy)",
    )
    walk_parser.add_argument(
        "--video", help="render the run offscreen: .mp4 (needs imageio-ffmpeg), .gif, or a folder"
    )
    walk_parser.set_defaults(run=_walk)


def add_preview(commands: argparse._SubParsersAction) -> None:
    preview = commands.add_parser(
        "preview", help="kinematic preview without physics: the engine's targets, rendered"
    )
    gait_option(preview)
    robot_option(preview)
    command_options(preview, default_vx=0.1)
    preview.add_argument("--seconds", type=float, default=3.0, help="time to preview (3 s)")
    preview.add_argument("--video", required=True, help=".mp4, .gif, or a folder for PNG frames")
    preview.set_defaults(run=_preview)


def add_export(commands: argparse._SubParsersAction) -> None:
    export = commands.add_parser("export", help="write a robot's simulation model")
    export.add_argument("format", choices=("mjcf",), help="mjcf: MuJoCo XML")
    robot_option(export)
    export.add_argument("-o", "--output", required=True, help="output file (.xml)")
    export.add_argument(
        "--timestep", type=float, default=0.002, help="physics step, s (0.002; as `walk`)"
    )
    export.add_argument("--friction", type=float, help="floor friction (robot file's)")
    export.set_defaults(run=_export)


def _walk(arguments: argparse.Namespace) -> None:
    from quadgait.sim import run
    from quadgait.sim.model import Variation

    if not arguments.seconds > 0:
        raise ValueError(f"--seconds must be more than 0 s, got {arguments.seconds:g}")
    if not 0 <= arguments.settle < arguments.seconds:
        raise ValueError(
            f"--settle must lie in 0 to --seconds ({arguments.seconds:g} s), "
            f"got {arguments.settle:g}: the run is measured after it"
        )
    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait or robot.default_gait, robot)
    if arguments.max:
        arrays = GaitArrays.of(robot, [gait])
        limits = feasibility.step_limits(robot, arrays)
        command = feasibility.largest_command(arrays, limits, arguments.max)[0]
    else:
        command = Command(arguments.vx, arguments.vy, arguments.wz).as_array()
    variation = Variation(
        strength=arguments.strength,
        com_offset=tuple(arguments.com_offset),
        extra_mass=arguments.extra_mass,
        floor_friction=arguments.friction,
        timestep=arguments.timestep,
        floor=_floor(arguments),
    )
    if arguments.record:
        _check_writable(arguments.record)
    if arguments.robust:
        if arguments.record or arguments.video:
            raise ValueError("--record and --video show one run; leave out --robust for them")
        if arguments.floor != "flat":
            raise ValueError("--robust walks its own floors; leave out --floor")
        result, _ = run.walk_robust(
            robot, gait, command, arguments.seconds, arguments.settle, variation, arguments.seed
        )
        recording = None
    else:
        result, recording = run.walk(
            robot,
            gait,
            command,
            arguments.seconds,
            arguments.settle,
            variation,
            record=bool(arguments.record or arguments.video),
        )
    data = {"robot": robot.name, "gait": gait.name, "robust": arguments.robust, **result.as_dict()}
    if recording is not None and arguments.record:
        calibration = _calibration_of(arguments.gait or robot.default_gait)
        recording.save(arguments.record, robot.joint_names, "quadgait walk", calibration)
        data["record"] = arguments.record
    if recording is not None and arguments.video:
        from quadgait.sim.render import render

        data["video_frames"] = render(robot, recording, arguments.video)
        data["video"] = arguments.video
    if arguments.json:
        print(json.dumps(data))
        return
    _print_walk(robot, gait, command, result, arguments.robust)
    for key in ("record", "video"):
        if key in data:
            print(f"wrote {data[key]}")


def _floor(arguments: argparse.Namespace):
    from quadgait.sim.conditions import FLOOR_CELL, FLOOR_SIZE
    from quadgait.sim.floor import Floor

    if arguments.floor == "flat":
        return None
    if not 0 < arguments.floor_height <= 20:
        raise ValueError(f"--floor-height must be within 0…20 mm, got {arguments.floor_height:g}")
    height = arguments.floor_height / 1000
    return Floor(arguments.floor, height, arguments.seed, size=FLOOR_SIZE, cell=FLOOR_CELL)


def _check_writable(path: str) -> None:
    """Fail before the run, not after it, where the recording cannot be written."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ValueError(f"cannot record to {path}: no folder {folder}")
    if not os.access(folder, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise ValueError(f"cannot record to {path}: permission denied")


def _calibration_of(gait: str):
    """The odometry calibration kept beside a gait file or shipped preset (None if none)."""
    from quadgait import calibration

    path = Path(gait) if Path(gait).is_file() else gait_module.PRESETS_DIR / f"{gait}.yaml"
    beside = calibration.beside(path)
    return calibration.load(beside) if beside.exists() else None


def _print_walk(robot, gait, command: np.ndarray, result, robust: bool) -> None:
    """What `quadgait walk` says of a run (its `WalkResult`), in words."""
    worst = f" (worst of {len(ROBUST_CONDITIONS)} conditions)" if robust else ""
    print(f"{robot.title}, gait {gait.name!r}{worst}")
    print(f"commanded (vx, vy, wz): {np.round(command, 4).tolist()}  applied: {result.applied}")
    print(
        f"measured: vx {result.vx * 1000:.1f} mm/s, vy {result.vy * 1000:.1f} mm/s, "
        f"wz {result.wz:.3f} rad/s over {result.seconds - result.settle:g} s after settling"
    )
    print(f"distance {result.distance:.3f} m, heading drift {result.heading_drift:.3f} rad")
    print(
        f"roll rms/max {np.degrees(result.roll_rms):.1f}/{np.degrees(result.roll_max):.1f}°, "
        f"pitch rms/max {np.degrees(result.pitch_rms):.1f}/{np.degrees(result.pitch_max):.1f}°"
    )
    print(f"fell: yes, at {result.fell_at:.2f} s" if result.fell else "fell: no")
    print(f"foot slip {result.slip * 1000:.1f} mm/s")
    print(f"swing contact {result.swing_contact:.1%} of swing time (a paw touched the floor)")
    print(
        "physics steps with a joint past its motor's no-load speed "
        f"{result.over_no_load_speed:.1%}, past its stall torque {result.over_stall_torque:.1%}"
    )
    # Two speed limits, each named: the one the engine keeps its targets to, and the motor's.
    print("joint speed, rad/s: p99 in the physics; recommended: the robot file's max_speed, which")
    print("  the engine's targets keep to; no-load: the motor's, where its torque falls to zero")
    print("torque at the joint, N·m: p99 in the physics; stall: the servo's stall torque")
    print(f"{'joint':12s} {'speed p99':>10s} {'recommended':>12s} {'no-load':>8s}"
          f" {'torque p99':>13s} {'stall':>7s}")  # fmt: skip
    no_load = robot.joint_array("no_load_speed").reshape(12)  # `walk` never scales it
    for index, name in enumerate(robot.joint_names):
        speed, speed_limit = result.joint_speed_p99[index], result.joint_speed_limit[index]
        torque, torque_limit = result.torque_p99[index], result.torque_limit[index]
        print(
            f"{name:12s} {speed:10.3f} {speed_limit:12.3f} {no_load[index]:8.3f}"
            f" {torque:13.3f} {torque_limit:7.3f}"
        )


def _preview(arguments: argparse.Namespace) -> None:
    from quadgait.sim.render import preview, render

    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait or robot.default_gait, robot)
    if not arguments.seconds > 0:
        raise ValueError(f"--seconds must be more than 0 s, got {arguments.seconds:g}")
    command = Command(arguments.vx, arguments.vy, arguments.wz).as_array()
    recording = preview(robot, gait, command, arguments.seconds)
    frames = render(robot, recording, arguments.video)
    print(f"wrote {arguments.video} ({frames} images, kinematic preview, no physics)")


def _export(arguments: argparse.Namespace) -> None:
    from quadgait.files import write_atomically
    from quadgait.sim.model import Variation, to_mjcf

    robot = robots.load(arguments.robot)
    variation = Variation(timestep=arguments.timestep, floor_friction=arguments.friction)
    write_atomically(arguments.output, to_mjcf(robot, variation))
    print(f"wrote {arguments.output}")
