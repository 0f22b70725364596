"""Options several `quadgait` sub-commands share: which robot, which gait, which walk command,
where the web page is served."""

from __future__ import annotations

import argparse

from quadgait import robots


def robot_option(sub: argparse.ArgumentParser) -> None:
    sub.add_argument(
        "--robot",
        default="ers210",
        help=f"robot name ({', '.join(robots.available())}) or robot file (default: ers210)",
    )


def gait_option(sub: argparse.ArgumentParser, what: str = "preset name or gait file") -> None:
    """`--gait`, defaulting to the robot's own (its file's `default_gait`): resolve it with
    `arguments.gait or robot.default_gait`."""
    sub.add_argument("--gait", help=f"{what} (default: the robot's own, e.g. ers210-trot)")


def command_options(sub: argparse.ArgumentParser, default_vx: float = 0.0) -> None:
    sub.add_argument("--vx", type=float, default=default_vx, help="forward speed, m/s")
    sub.add_argument("--vy", type=float, default=0.0, help="leftward speed, m/s")
    sub.add_argument("--wz", type=float, default=0.0, help="turn rate, rad/s, counter-clockwise")


def page_options(sub: argparse.ArgumentParser, what: str = "") -> None:
    """`--port` and `--host` of a studio page (`what` prefixes their help: "studio: ")."""
    sub.add_argument("--port", type=int, default=8080, help=f"{what}web page port (8080)")
    sub.add_argument(
        "--host",
        default="127.0.0.1",
        help=f"{what}web page address to bind (127.0.0.1: this machine only)",
    )
