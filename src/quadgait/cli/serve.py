"""The long-running commands: the robot's control loop and TCP server, and the studio.

    quadgait robot                              the simulated robot on 127.0.0.1:7710
    quadgait robot --backend pupper --servos F  a real Stanford Pupper (pigpiod), safely started
    quadgait studio                             the gait designer in the browser, live

Both run until Ctrl-C; the studio starts a simulated robot unless --robot names one.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from quadgait import gait as gait_module
from quadgait import robots
from quadgait.cli import options
from quadgait.cli.options import gait_option, page_options, robot_option
from quadgait.hardware.servos import WATCHDOG
from quadgait.link.protocol import DEFAULT_PORT
from quadgait.record import RecordingError


def add_robot(commands: argparse._SubParsersAction) -> None:
    robot_parser = commands.add_parser(
        "robot", help="run the (simulated) robot: the control loop and its TCP server"
    )
    robot_option(robot_parser)
    gait_option(robot_parser, "gait to start with")
    robot_parser.add_argument("--host", default="127.0.0.1", help="address to bind (127.0.0.1)")
    robot_parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"TCP port ({DEFAULT_PORT})"
    )
    options.token_options(
        robot_parser, "the token clients must present (needed to bind beyond loopback)"
    )
    robot_parser.add_argument(
        "--gaits-dir", default="robot-gaits", help="where save_gait keeps named gaits"
    )
    robot_parser.add_argument(
        "--record",
        metavar="RUN.mcap",
        help="record every frame from the start to this MCAP file (docs/recordings.md)",
    )
    robot_parser.add_argument(
        "--recordings-dir",
        default="robot-recordings",
        help="where recordings that clients start (the studio's Record button) go",
    )
    robot_parser.add_argument(
        "--backend",
        choices=("sim", "pupper", "dynamixel"),
        default="sim",
        help="the body to drive: sim (the MuJoCo robot, default), pupper (twelve PWM servos "
        "through pigpiod; pip install 'quadgait[pupper]'), dynamixel (Protocol 2.0 bus servos; "
        "pip install 'quadgait[dynamixel]'); docs/hardware.md",
    )
    robot_parser.add_argument(
        "--servos",
        metavar="SERVOS.yaml",
        help="the real robot's servo calibration file (needed with --backend pupper or "
        "dynamixel; docs/examples/pupper-servos.yaml, dynamixel-servos.yaml)",
    )
    robot_parser.add_argument(
        "--pigpio",
        metavar="HOST:PORT",
        default="localhost:8888",
        help="where pigpiod listens, for --backend pupper (localhost:8888)",
    )
    robot_parser.add_argument(
        "--watchdog",
        metavar="MS",
        type=_watchdog_ms,
        help=f"with --backend pupper or dynamixel: make the servos limp after this long without "
        f"a frame ({WATCHDOG_MS[0]}..{WATCHDOG_MS[1]} ms; {round(WATCHDOG * 1000)} ms by default; "
        "longer only where a loaded computer stalls the loop, docs/hardware.md)",
    )
    robot_parser.add_argument(
        "--no-realtime-priority",
        action="store_true",
        help="don't ask for real-time scheduling of the control loop (SCHED_FIFO where "
        "allowed; never with --backend dynamixel, whose library busy-waits on the port)",
    )
    robot_parser.set_defaults(run=_robot)


WATCHDOG_MS = (20, 500)
"""ms the servo watchdog may be set to: more than two frames of 8 ms, and at most half a
second of a robot walking on with nothing driving it."""


def _watchdog_ms(text: str) -> float:
    """--watchdog MS, in s, within `WATCHDOG_MS`."""
    low, high = WATCHDOG_MS
    try:
        ms = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"takes milliseconds, {low}..{high}; got {text!r}"
        ) from None
    if not low <= ms <= high:  # (False for NaN too)
        raise argparse.ArgumentTypeError(f"takes {low}..{high} ms, got {text}")
    return ms / 1000


def add_studio(commands: argparse._SubParsersAction) -> None:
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
    page_options(studio)
    studio.add_argument(
        "--model",
        help="robot file or name: the one to simulate (default ers210), or, with --robot, "
        "the running robot's file if quadgait does not ship it",
    )
    gait_option(studio, "gait the simulated robot starts with")
    studio.add_argument(
        "--robot-port", type=int, default=DEFAULT_PORT, help="simulated robot's TCP port"
    )
    studio.add_argument("--gaits-dir", default="robot-gaits", help="where the robot saves gaits")
    studio.add_argument(
        "--recordings-dir",
        default="robot-recordings",
        help="where the simulated robot keeps what the Record button records",
    )
    options.token_options(studio, "the robot's token, if it asks for one")
    studio.set_defaults(run=_studio)


def _robot(arguments: argparse.Namespace) -> int:

    from quadgait.link.robot import Controller
    from quadgait.link.server import serve
    from quadgait.sim.backend import SimulatedBackend

    token = options.token(arguments)  # a bad --token-file fails before the robot starts
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    robot = robots.load(arguments.robot)
    gait = gait_module.resolve(arguments.gait or robot.default_gait, robot)
    if arguments.backend == "sim" and arguments.watchdog is not None:
        raise ValueError(
            "--watchdog is the real servos' (--backend pupper or dynamixel); the simulated "
            "robot has none"
        )
    # Without hardware, the simulated body; a real one is stood up safely by the controller.
    body = SimulatedBackend(robot) if arguments.backend == "sim" else _real_body(arguments, robot)
    # A real robot's servos can be calibrated while it runs (the studio's Servos tab).
    guide = None
    if arguments.backend != "sim":
        from quadgait.hardware.servo_guide import Guide

        guide = Guide(robot, body, path=arguments.servos)
    controller = Controller(
        robot,
        gait,
        body,
        gait_store=Path(arguments.gaits_dir),
        recordings=Path(arguments.recordings_dir),
        priority=_realtime(arguments),
        servo_guide=guide,
    )
    controller.background.start()  # (its imports now, not when the first studio connects)
    if arguments.record:
        try:
            controller.start_recording(Path(arguments.record))
        except RecordingError as error:
            raise SystemExit(f"quadgait robot: {error}") from None
    serve(controller, arguments.host, arguments.port, token)
    return 0  # stopped by Ctrl-C or SIGTERM: a server's ordinary end


def _realtime(arguments: argparse.Namespace) -> bool:
    """Whether the control loop asks for real-time scheduling. Not with the Dynamixel bus:
    its library waits for each reply by polling the port without sleeping, and at SCHED_FIFO
    that poll holds a core ahead of the kernel threads that deliver the bytes it waits for
    (bench_hardware on a loaded machine: 146-175 late frames and 118-126 failed reads in 45 s
    with it, 4-5 and 0-1 without; docs/performance.md)."""
    if arguments.no_realtime_priority:
        return False
    if arguments.backend == "dynamixel":
        logging.getLogger("quadgait.robot").info(
            "no real-time scheduling with the Dynamixel bus (its library busy-waits on the port)"
        )
        return False
    return True


def _real_body(arguments: argparse.Namespace, robot):
    """A real robot's body (docs/hardware.md): its servos from their calibration file, checked
    before anything is sent, behind the safe start, safe stop, guard and watchdog."""
    from quadgait.hardware import ServoBackend, open_servos

    if not arguments.servos:
        raise SystemExit(
            f"quadgait robot: --backend {arguments.backend} needs --servos SERVOS.yaml, the "
            "servos' calibration file (docs/hardware.md says how to make one)"
        )
    servos = open_servos(arguments.backend, arguments.servos, robot, pigpio=arguments.pigpio)
    watchdog = WATCHDOG if arguments.watchdog is None else arguments.watchdog
    return ServoBackend(robot, servos, watchdog=watchdog)


def _studio(arguments: argparse.Namespace) -> int:
    from quadgait.studio.launch import run

    token, secret = options.token(arguments), options.page_secret(arguments)
    run(
        arguments.robot,
        arguments.port,
        arguments.host,
        arguments.model,
        arguments.gait,
        arguments.robot_port,
        arguments.gaits_dir,
        token,
        arguments.recordings_dir,
        secret,
        arguments.light,
    )
    return 0  # stopped by Ctrl-C or SIGTERM: a server's ordinary end
