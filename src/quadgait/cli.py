"""The `quadgait` command: kinematics, gaits, figures and a demo run from the shell.

    quadgait fk --leg fl 0.1 0.2 1.0            joint angles -> paw position
    quadgait ik --leg fl 0.02 0.013 -0.09       paw position -> joint angles (both knees)
    quadgait gait show trot                     a gait's parameters, step limits, top speeds
    quadgait plot timing --gait trot -o t.png   the paper's Figs. 3, 2, 7 for any gait
    quadgait studio                             the gait designer in the browser, live
    quadgait tune -o fast.yaml                  search for the fastest honest gait
    quadgait demo                               run the motion engine and draw the figures

Every subcommand has --help. Errors (bad values, unreachable points, broken files) print one
clear message and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from quadgait import __version__, kinematics, robots, walk
from quadgait import gait as gait_module
from quadgait.tune import command as tune_command


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    arguments = parser.parse_args(argv)
    if not hasattr(arguments, "run"):
        parser.print_help()
        return 0
    try:
        return arguments.run(arguments) or 0
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        sys.stderr.close()
        return 0
    except (ValueError, OSError) as error:  # our errors are ValueErrors that say what is wrong
        print(f"quadgait: error: {error}", file=sys.stderr)
        return 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quadgait",
        description="Design, inspect and run dynamic gaits for 12-DOF quadruped robots.",
    )
    parser.add_argument("--version", action="version", version=f"quadgait {__version__}")
    commands = parser.add_subparsers(title="commands", metavar="COMMAND")

    def robot_option(sub: argparse.ArgumentParser) -> None:
        sub.add_argument(
            "--robot",
            default="ers210",
            help=f"robot name ({', '.join(robots.available())}) or robot file (default: ers210)",
        )

    fk = commands.add_parser("fk", help="forward kinematics: joint angles -> paw position")
    robot_option(fk)
    fk.add_argument("--leg", default="fl", choices=robots.LEG_NAMES, help="which leg")
    fk.add_argument("angles", nargs=3, type=float, metavar="ANGLE", help="θ1 θ2 θ3 in rad")
    fk.add_argument("--degrees", action="store_true", help="angles are in degrees")
    fk.add_argument("--json", action="store_true", help="print one JSON object")
    fk.set_defaults(run=_forward)

    ik = commands.add_parser("ik", help="inverse kinematics: paw position -> joint angles")
    robot_option(ik)
    ik.add_argument("--leg", default="fl", choices=robots.LEG_NAMES, help="which leg")
    ik.add_argument("paw", nargs=3, type=float, metavar="XYZ", help="paw x y z in m, leg frame")
    ik.add_argument("--knee", type=int, choices=(1, -1), help="knee branch (default: both)")
    ik.add_argument("--json", action="store_true", help="print one JSON object")
    ik.set_defaults(run=_inverse)

    gait = commands.add_parser("gait", help="show or list gaits")
    gait_commands = gait.add_subparsers(title="gait commands", metavar="ACTION")
    show = gait_commands.add_parser("show", help="a gait's parameters, step limits, top speeds")
    show.add_argument("gait", help="preset name (walk, trot, pace, bound, gallop) or gait file")
    robot_option(show)
    show.add_argument("--json", action="store_true", help="print one JSON object")
    show.set_defaults(run=_gait_show)
    listing = gait_commands.add_parser("list", help="the shipped gaits")
    listing.set_defaults(run=_gait_list)

    plot = commands.add_parser("plot", help="draw the paper's figures for a gait")
    plot.add_argument(
        "figure",
        choices=("timing", "stroke", "steps"),
        help="timing: Fig. 3 timing diagram; stroke: Fig. 2 stroke shapes; steps: Fig. 7 limits",
    )
    plot.add_argument("--gait", default="trot", help="preset name or gait file (default: trot)")
    robot_option(plot)
    _command_options(plot)
    plot.add_argument("-o", "--output", required=True, help="output file (.png, .svg, .pdf)")
    plot.set_defaults(run=_plot)

    walk_parser = commands.add_parser(
        "walk", help="walk the simulated robot (MuJoCo) and report what its body did"
    )
    walk_parser.add_argument("--gait", default="trot", help="preset name or gait file")
    robot_option(walk_parser)
    _command_options(walk_parser)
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
        help="run at physics steps 2 and 1 ms and floor frictions 0.8 and 1.0; report the worst",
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
    walk_parser.add_argument("--record", help="save time, torso pose, joints, targets (.npz)")
    walk_parser.add_argument(
        "--video", help="render the run offscreen: .mp4 (needs imageio-ffmpeg), .gif, or a folder"
    )
    walk_parser.set_defaults(run=_walk)

    preview = commands.add_parser(
        "preview", help="kinematic preview without physics: the engine's targets, rendered"
    )
    preview.add_argument("--gait", default="trot", help="preset name or gait file")
    robot_option(preview)
    _command_options(preview, default_vx=0.1)
    preview.add_argument("--seconds", type=float, default=3.0, help="time to preview (3 s)")
    preview.add_argument("--video", required=True, help=".mp4, .gif, or a folder for PNG frames")
    preview.set_defaults(run=_preview)

    robot_parser = commands.add_parser(
        "robot", help="run the (simulated) robot: the control loop and its TCP server"
    )
    robot_option(robot_parser)
    robot_parser.add_argument("--gait", default="trot", help="gait to start with")
    robot_parser.add_argument("--host", default="127.0.0.1", help="address to bind (127.0.0.1)")
    robot_parser.add_argument("--port", type=int, default=7710, help="TCP port (7710)")
    robot_parser.add_argument("--token", help="required of clients; needed to bind beyond loopback")
    robot_parser.add_argument(
        "--gaits-dir", default="robot-gaits", help="where save_gait keeps named gaits"
    )
    robot_parser.set_defaults(run=_robot)

    studio = commands.add_parser(
        "studio",
        help="the gait designer in the browser, live on a (simulated) robot",
        description="Start the simulated robot (unless --robot names a running one) and the "
        "studio web app; open the printed URL in a browser.",
    )
    studio.add_argument(
        "--robot",
        metavar="HOST:PORT",
        help="a running robot to use (default: start a simulated one)",
    )
    studio.add_argument("--port", type=int, default=8080, help="web page port (8080)")
    studio.add_argument(
        "--host",
        default="127.0.0.1",
        help="web page address to bind (127.0.0.1: this machine only)",
    )
    studio.add_argument(
        "--model",
        help="robot file or name: the one to simulate (default ers210), or, with --robot, "
        "the running robot's file if quadgait does not ship it",
    )
    studio.add_argument("--gait", default="trot", help="gait the simulated robot starts with")
    studio.add_argument("--robot-port", type=int, default=7710, help="simulated robot's TCP port")
    studio.add_argument("--gaits-dir", default="robot-gaits", help="where the robot saves gaits")
    studio.add_argument("--token", help="the robot's token, if it asks for one")
    studio.set_defaults(run=_studio)

    export = commands.add_parser("export", help="write a robot's simulation model")
    export.add_argument("format", choices=("mjcf",), help="mjcf: MuJoCo XML")
    robot_option(export)
    export.add_argument("-o", "--output", required=True, help="output file (.xml)")
    export.add_argument(
        "--timestep", type=float, default=0.002, help="physics step, s (0.002; as `walk`)"
    )
    export.add_argument("--friction", type=float, help="floor friction (robot file's)")
    export.set_defaults(run=_export)

    tune_command.add_parser(commands, robot_option)

    demo = commands.add_parser("demo", help="run the motion engine on a gait and draw its figures")
    demo.add_argument("--gait", default="trot", help="preset name or gait file (default: trot)")
    robot_option(demo)
    _command_options(demo, default_vx=0.15)
    demo.add_argument("--seconds", type=float, default=2.0, help="time to run (default 2 s)")
    demo.add_argument("--out", default="out", help="folder for the figures (default: out)")
    demo.set_defaults(run=_demo)
    return parser


def _command_options(sub: argparse.ArgumentParser, default_vx: float = 0.0) -> None:
    sub.add_argument("--vx", type=float, default=default_vx, help="forward speed, m/s")
    sub.add_argument("--vy", type=float, default=0.0, help="leftward speed, m/s")
    sub.add_argument("--wz", type=float, default=0.0, help="turn rate, rad/s, counter-clockwise")


def _print(data: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(data))
        return
    for key, value in data.items():
        print(f"{key}: {value}")


def _forward(arguments: argparse.Namespace) -> None:
    leg = robots.load(arguments.robot).legs[arguments.leg]
    angles = np.radians(arguments.angles) if arguments.degrees else np.array(arguments.angles)
    paw = kinematics.forward(leg, angles)
    _print(
        {
            "leg": leg.name,
            "angles": [round(float(a), 9) for a in angles],
            "paw": [round(float(p), 9) for p in paw],
            "within_limits": bool(kinematics.within_limits(leg, angles)),
        },
        arguments.json,
    )


def _inverse(arguments: argparse.Namespace) -> None:
    leg = robots.load(arguments.robot).legs[arguments.leg]
    paw = np.array(arguments.paw)
    branches = [arguments.knee] if arguments.knee else [1, -1]
    solutions = []
    for knee in branches:
        angles = kinematics.inverse(leg, paw, knee=knee)
        solutions.append(
            {
                "knee": knee,
                "angles": [round(float(a), 9) for a in angles],
                "degrees": [round(float(a), 4) for a in np.degrees(angles)],
                "within_limits": bool(kinematics.within_limits(leg, angles)),
            }
        )
    _print({"leg": leg.name, "paw": list(arguments.paw), "solutions": solutions}, arguments.json)


def _gait_list(arguments: argparse.Namespace) -> None:
    for path in sorted(gait_module.PRESETS_DIR.glob("*.yaml")):
        preset = gait_module.load(path)
        feasible = ", ".join(
            f"{robot}: {'yes' if ok else 'no'}" for robot, ok in preset.expected_feasible.items()
        )
        print(f"{path.stem:12s} {preset.description}  [{feasible}]")


def _gait_show(arguments: argparse.Namespace) -> None:
    from quadgait import plots

    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    arrays = walk.GaitArrays.of(robot, [gait])
    limits = walk.step_limits(robot, arrays)
    directions = ("forward", "backward", "sideways", "turn")
    top = {
        name: float(np.abs(walk.largest_command(arrays, limits, name)[0]).max())
        for name in directions
    }
    physical = {name: float(walk.stance_speed_limit(robot, arrays, name)[0]) for name in directions}
    # What the engine really commands at the top forward speed, through its servo rate limit.
    forward = walk.largest_command(arrays, limits, "forward")[0]
    commanded = plots.commanded_stroke(robot, gait, forward)

    def per_leg_mm(values: np.ndarray) -> dict[str, float]:
        return dict(zip(robots.LEG_NAMES, (values * 1000).round(2).tolist(), strict=True))

    data = {
        "gait": gait.model_dump(mode="json"),
        "robot": robot.name,
        "leg_phase_offsets": dict(
            zip(robots.LEG_NAMES, gait.leg_phase_offsets.tolist(), strict=True)
        ),
        "max_step_forward_m": dict(
            zip(robots.LEG_NAMES, limits.length[0, :, 0].round(5).tolist(), strict=True)
        ),
        "largest_command": {
            "forward_m_s": top["forward"],
            "backward_m_s": top["backward"],
            "sideways_m_s": top["sideways"],
            "turn_rad_s": top["turn"],
        },
        "stance_speed_limit": {
            "forward_m_s": physical["forward"],
            "backward_m_s": physical["backward"],
            "sideways_m_s": physical["sideways"],
            "turn_rad_s": physical["turn"],
        },
        "commanded_at_largest_forward": {
            "command": forward.round(5).tolist(),
            "stance_departure_mm": per_leg_mm(commanded.stance_departure),
            "lift_height_mm": per_leg_mm(commanded.lift),
            "designed_lift_height_mm": per_leg_mm(arrays.lift[0]),
        },
    }
    if arguments.json:
        print(json.dumps(data))
        return
    print(gait.to_yaml(), end="")
    print(f"# on {robot.name}:")
    for key in ("leg_phase_offsets", "max_step_forward_m", "largest_command", "stance_speed_limit"):
        print(f"#   {key}: {data[key]}")
    print("#   (largest_command: what the step limits allow; stance_speed_limit: what the")
    print("#   joint speed limits allow a stance paw here; `quadgait walk` measures real speed)")
    at_top = data["commanded_at_largest_forward"]
    print(f"#   at the largest forward command, vx {forward[0]:.3f} m/s, the rate-limited targets:")
    print(
        f"#     stance path departs from the designed one by at most (mm): "
        f"{at_top['stance_departure_mm']}"
    )
    print(
        f"#     lift height (mm): {at_top['lift_height_mm']} "
        f"(designed {at_top['designed_lift_height_mm']})"
    )


def _command(arguments: argparse.Namespace) -> walk.Command | None:
    if arguments.vx == arguments.vy == arguments.wz == 0.0:
        return None
    return walk.Command(arguments.vx, arguments.vy, arguments.wz)


def _walk(arguments: argparse.Namespace) -> None:
    from quadgait.sim import run
    from quadgait.sim.model import Variation

    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    if arguments.max:
        arrays = walk.GaitArrays.of(robot, [gait])
        limits = walk.step_limits(robot, arrays)
        command = walk.largest_command(arrays, limits, arguments.max)[0]
    else:
        command = walk.Command(arguments.vx, arguments.vy, arguments.wz).as_array()
    variation = Variation(
        strength=arguments.strength,
        com_offset=tuple(arguments.com_offset),
        extra_mass=arguments.extra_mass,
        floor_friction=arguments.friction,
        timestep=arguments.timestep,
    )
    if arguments.robust:
        if arguments.record or arguments.video:
            raise ValueError("--record and --video show one run; leave out --robust for them")
        result, _ = run.walk_robust(
            robot, gait, command, arguments.seconds, arguments.settle, variation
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
        recording.save(arguments.record, robot.joint_names)
        data["record"] = arguments.record
    if recording is not None and arguments.video:
        from quadgait.sim.render import render

        data["video_frames"] = render(robot, recording, arguments.video)
        data["video"] = arguments.video
    if arguments.json:
        print(json.dumps(data))
        return
    print(
        f"{robot.title}, gait {gait.name!r}{' (worst of 4 conditions)' if arguments.robust else ''}"
    )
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
        f"physics steps with a joint past its no-load speed {result.over_no_load_speed:.1%}, "
        f"past its stall torque {result.over_stall_torque:.1%}"
    )
    print("joint        speed p99 / limit (rad/s)   torque at the joint p99 / limit (N·m)")
    for index, name in enumerate(robot.joint_names):
        speed, speed_limit = result.joint_speed_p99[index], result.joint_speed_limit[index]
        torque, torque_limit = result.torque_p99[index], result.torque_limit[index]
        print(f"{name:12s} {speed:8.3f} / {speed_limit:.3f}   {torque:8.3f} / {torque_limit:.3f}")
    for key in ("record", "video"):
        if key in data:
            print(f"wrote {data[key]}")


def _preview(arguments: argparse.Namespace) -> None:
    from quadgait.sim.render import preview, render

    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    command = walk.Command(arguments.vx, arguments.vy, arguments.wz).as_array()
    recording = preview(robot, gait, command, arguments.seconds)
    frames = render(robot, recording, arguments.video)
    print(f"wrote {arguments.video} ({frames} images, kinematic preview, no physics)")


def _robot(arguments: argparse.Namespace) -> None:
    import logging

    from quadgait.link.robot import Controller
    from quadgait.link.server import serve

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    controller = Controller(robot, gait, gait_store=Path(arguments.gaits_dir))
    serve(controller, arguments.host, arguments.port, arguments.token)


def _studio(arguments: argparse.Namespace) -> None:
    from quadgait.link.server import is_loopback
    from quadgait.studio.launch import run

    if not is_loopback(arguments.host):
        print(
            f"warning: the studio on {arguments.host} lets anyone who reaches it drive the robot",
            file=sys.stderr,
        )
    run(
        arguments.robot,
        arguments.port,
        arguments.host,
        arguments.model,
        arguments.gait,
        arguments.robot_port,
        arguments.gaits_dir,
        arguments.token,
    )


def _export(arguments: argparse.Namespace) -> None:
    from quadgait.files import write_atomically
    from quadgait.sim.model import Variation, to_mjcf

    robot = robots.load(arguments.robot)
    variation = Variation(timestep=arguments.timestep, floor_friction=arguments.friction)
    write_atomically(arguments.output, to_mjcf(robot, variation))
    print(f"wrote {arguments.output}")


def _plot(arguments: argparse.Namespace) -> None:
    from quadgait import plots

    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    if arguments.figure == "timing":
        figure = plots.timing(gait)
    elif arguments.figure == "stroke":
        figure = plots.stroke(gait, robot, _command(arguments))
    else:
        figure = plots.steps(gait, robot, _command(arguments))
    plots.save(figure, arguments.output)
    print(f"wrote {arguments.output}")


def _demo(arguments: argparse.Namespace) -> None:
    from quadgait import plots
    from quadgait.engine import Engine

    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    command = walk.Command(arguments.vx, arguments.vy, arguments.wz)
    engine = Engine(robot, gait)
    frames = max(1, round(arguments.seconds / engine.frame))
    started = time.perf_counter()
    targets = np.array([engine.step(command) for _ in range(frames)])
    elapsed = time.perf_counter() - started
    speeds = np.abs(np.diff(targets, axis=0)).max(axis=0) / engine.frame
    print(f"quadgait {__version__}: {robot.title}, gait {gait.name!r}")
    print(
        f"ran {frames} motion frames of {engine.frame * 1000:g} ms "
        f"({frames * engine.frame:g} s of walking) in {elapsed * 1000:.1f} ms"
    )
    print(f"command {command}; applied {np.round(engine.command, 4).tolist()}", end="")
    print(f" (scaled ×{engine.scale:.3f} by the step limits)" if engine.clipped else "")
    print("joint        last target (deg)   peak speed (rad/s)   limit (rad/s)")
    limits = robot.joint_array("max_speed").reshape(12)
    for name, target, speed, limit in zip(
        engine.joint_names, targets[-1], speeds, limits, strict=True
    ):
        print(f"{name:12s} {np.degrees(target):10.2f} {speed:20.3f} {limit:15.3f}")
    folder = Path(arguments.out)
    for name, figure in (
        ("timing", plots.timing(gait, marker=engine.clock)),
        ("stroke", plots.stroke(gait, robot, command)),
        ("steps", plots.steps(gait, robot, command)),
    ):
        path = folder / f"{gait.name}-{name}.png"
        plots.save(figure, path)
        print(f"wrote {path}")


if __name__ == "__main__":
    raise SystemExit(main())
