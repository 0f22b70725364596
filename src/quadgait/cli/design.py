"""The designer's commands: kinematics, gaits, figures and the engine demo, without a simulator.

quadgait fk --leg fl 0.1 0.2 1.0            joint angles -> paw position
quadgait ik --leg fl 0.02 0.013 -0.09       paw position -> joint angles (both knees)
quadgait gait show trot                     a gait's parameters, step limits, top speeds
quadgait plot timing --gait trot -o t.png   the paper's Figs. 3, 2, 7 for any gait
quadgait demo                               run the motion engine and draw the figures
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from quadgait import __version__, gait_record, kinematics, robots
from quadgait import gait as gait_module
from quadgait.cli.options import command_options, robot_option
from quadgait.command import Command
from quadgait.feasibility import walkable
from quadgait.gait_report import gait_report


def add_fk(commands: argparse._SubParsersAction) -> None:
    fk = commands.add_parser("fk", help="forward kinematics: joint angles -> paw position")
    robot_option(fk)
    fk.add_argument("--leg", default="fl", choices=robots.LEG_NAMES, help="which leg")
    fk.add_argument("angles", nargs=3, type=float, metavar="ANGLE", help="θ1 θ2 θ3 in rad")
    fk.add_argument("--degrees", action="store_true", help="angles are in degrees")
    fk.add_argument("--json", action="store_true", help="print one JSON object")
    fk.set_defaults(run=_forward)


def add_ik(commands: argparse._SubParsersAction) -> None:
    ik = commands.add_parser("ik", help="inverse kinematics: paw position -> joint angles")
    robot_option(ik)
    ik.add_argument("--leg", default="fl", choices=robots.LEG_NAMES, help="which leg")
    ik.add_argument("paw", nargs=3, type=float, metavar="XYZ", help="paw x y z in m, leg frame")
    ik.add_argument("--knee", type=int, choices=(1, -1), help="knee branch (default: both)")
    ik.add_argument("--json", action="store_true", help="print one JSON object")
    ik.set_defaults(run=_inverse)


def add_gait(commands: argparse._SubParsersAction) -> None:
    gait = commands.add_parser("gait", help="show or list gaits")
    gait_commands = gait.add_subparsers(title="gait commands", metavar="ACTION")
    show = gait_commands.add_parser("show", help="a gait's parameters, step limits, top speeds")
    show.add_argument("gait", help="preset name (walk, trot, pace, bound, gallop) or gait file")
    robot_option(show)
    show.add_argument("--json", action="store_true", help="print one JSON object")
    show.set_defaults(run=_gait_show)
    listing = gait_commands.add_parser(
        "list",
        help="the shipped gaits, and whether each robot can walk them",
        description="The shipped gaits. For each robot (or the one named) whether it can walk "
        "the gait, computed from its ranges, reach and joint speed limits, and if not why not.",
    )
    listing.add_argument("--robot", help="only this robot (name or robot file); default: all")
    listing.add_argument("--json", action="store_true", help="print one JSON object")
    listing.set_defaults(run=_gait_list)


def add_plot(commands: argparse._SubParsersAction) -> None:
    plot = commands.add_parser("plot", help="draw the paper's figures for a gait")
    plot.add_argument(
        "figure",
        choices=("timing", "stroke", "steps"),
        help="timing: Fig. 3 timing diagram; stroke: Fig. 2 stroke shapes; steps: Fig. 7 limits",
    )
    plot.add_argument("--gait", default="trot", help="preset name or gait file (default: trot)")
    robot_option(plot)
    command_options(plot)
    plot.add_argument("-o", "--output", required=True, help="output file (.png, .svg, .pdf)")
    plot.set_defaults(run=_plot)


def add_demo(commands: argparse._SubParsersAction) -> None:
    demo = commands.add_parser("demo", help="run the motion engine on a gait and draw its figures")
    demo.add_argument("--gait", default="trot", help="preset name or gait file (default: trot)")
    robot_option(demo)
    command_options(demo, default_vx=0.15)
    demo.add_argument("--seconds", type=float, default=2.0, help="time to run (default 2 s)")
    demo.add_argument("--out", default="out", help="folder for the figures (default: out)")
    demo.set_defaults(run=_demo)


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
    names = [arguments.robot] if arguments.robot else robots.available()
    chosen = [robots.load(name) for name in names]
    listing = []
    record = gait_record.load()
    for path in gait_module.gait_files():
        preset = gait_module.load(path)
        verdicts = {robot.name: walkable(robot, preset) for robot in chosen}
        physics = {
            robot.name: gait_record.verdict(robot, path.stem, record)
            for robot in chosen
            if verdicts[robot.name].ok
        }
        listing.append((path.stem, preset, verdicts, physics))
    if arguments.json:
        print(json.dumps({
            name: {
                "description": preset.description,
                "walkable": {robot: verdict.ok for robot, verdict in verdicts.items()},
                "largest_forward_m_s": {r: v.forward for r, v in verdicts.items() if v.ok},
                "why_not": {r: v.why_not for r, v in verdicts.items() if not v.ok},
                "physics": {r: {"walks": v.walks, "said": v.said} for r, v in physics.items()},
            }
            for name, preset, verdicts, physics in listing
        }))  # fmt: skip
        return
    for name, preset, verdicts, physics in listing:
        print(f"{name:12s} {preset.description}")
        for robot, verdict in verdicts.items():
            if verdict.ok:
                said = f"can take it, up to vx {verdict.forward:.3f} m/s commanded; "
                said += f"measured: {physics[robot].said}"
            else:
                said = f"cannot: {verdict.why_not}"
            print(f"{'':12s}   {robot}: {said}")


def _gait_show(arguments: argparse.Namespace) -> None:
    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait, robot)
    data = gait_report(robot, gait)
    if arguments.json:
        print(json.dumps(data))
        return
    print(gait.to_yaml(), end="")
    print(f"# on {robot.name}:")
    for key in ("leg_phase_offsets", "max_step_forward_m", "largest_command", "stance_speed_limit"):
        shown = data[key]
        if key in ("largest_command", "stance_speed_limit"):  # to 1 mm/s and 1 mrad/s (--json: all)
            shown = {name: round(value, 3) for name, value in shown.items()}
        print(f"#   {key}: {shown}")
    print("#   (largest_command: what the step limits allow; stance_speed_limit: what the")
    print("#   joint speed limits allow a stance paw here; `quadgait walk` measures real speed)")
    at_top = data["commanded_at_largest_forward"]
    vx = at_top["command"][0]
    print(f"#   at the largest forward command, vx {vx:.3f} m/s, the rate-limited targets:")
    print(
        f"#     stance path departs from the designed one by at most (mm): "
        f"{at_top['stance_departure_mm']}"
    )
    print(
        f"#     lift height (mm): {at_top['lift_height_mm']} "
        f"(designed {at_top['designed_lift_height_mm']})"
    )


def _command(arguments: argparse.Namespace) -> Command | None:
    if arguments.vx == arguments.vy == arguments.wz == 0.0:
        return None
    return Command(arguments.vx, arguments.vy, arguments.wz)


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
    command = Command(arguments.vx, arguments.vy, arguments.wz)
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
