"""Options several `quadgait` sub-commands share: which robot, which gait, which walk command,
where the web page is served, and the secrets: the robot's token and the page's secret.

A secret is read from a file only its owner may read (`--token-file`, `--secret-file`) or from
the environment (`QUADGAIT_TOKEN`, `QUADGAIT_STUDIO_SECRET`), never only from the command line,
which every user of the machine sees in the process list: `--token` still works, and warns.
"""

from __future__ import annotations

import argparse
import os
import stat
import sys

from quadgait import robots

TOKEN_VARIABLE = "QUADGAIT_TOKEN"
"""The environment variable that may hold the robot's token."""
SECRET_VARIABLE = "QUADGAIT_STUDIO_SECRET"
"""The environment variable that may hold the studio page's secret."""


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
    """`--port`, `--host`, `--secret-file` and `--light` of a studio page (`what` prefixes
    their help: "studio: "); `page_secret` reads the secret."""
    sub.add_argument("--port", type=int, default=8080, help=f"{what}web page port (8080)")
    sub.add_argument(
        "--host",
        default="127.0.0.1",
        help=f"{what}web page address to bind (127.0.0.1: this machine only; any other, "
        "0.0.0.0 included, and the page asks for a secret)",
    )
    sub.add_argument(
        "--secret-file",
        metavar="PATH",
        help=f"{what}the secret the page asks for, read from this file (only its owner may "
        f"read it: chmod 600), else from ${SECRET_VARIABLE}; by default a new one each "
        "start when --host is beyond loopback, printed in the page's address",
    )
    sub.add_argument(
        "--light",
        choices=("full", "plain"),  # quadgait.studio.scene.LIGHTS, not imported for a --help
        default="full",
        help=f"{what}how the 3D view is lit: full (shadows, environment light) or plain (no "
        "shadows: for a browser without a GPU, which then draws about twice as many frames "
        "a second)",
    )


def page_secret(arguments: argparse.Namespace) -> str | None:
    """The page's secret the user gave (`--secret-file`, else $QUADGAIT_STUDIO_SECRET), or
    None: then the studio makes one up if it is bound beyond loopback."""
    if arguments.secret_file is not None:
        return read_secret(arguments.secret_file, "--secret-file")
    return os.environ.get(SECRET_VARIABLE) or None


def token_options(sub: argparse.ArgumentParser, what: str) -> None:
    """`--token-file` and `--token`: the robot's token (`what` says what it is for); `token`
    reads it, from them or from $QUADGAIT_TOKEN."""
    sub.add_argument(
        "--token-file",
        metavar="PATH",
        help=f"{what}, read from this file (only its owner may read it: chmod 600); or set "
        f"${TOKEN_VARIABLE}",
    )
    sub.add_argument(
        "--token",
        help=f"{what}, given here: every user of this machine sees it in the process list, "
        f"so prefer --token-file or ${TOKEN_VARIABLE}",
    )


def token(arguments: argparse.Namespace) -> str | None:
    """The robot's token: from `--token-file`, `--token` (with a warning on stderr) or
    $QUADGAIT_TOKEN, in that order; None if none is given."""
    if arguments.token is not None and arguments.token_file is not None:
        raise ValueError("give the token once: --token-file or --token, not both")
    if arguments.token_file is not None:
        return read_secret(arguments.token_file, "--token-file")
    if arguments.token is not None:
        print(
            "quadgait: warning: a --token on the command line is seen by every user of this "
            f"machine (ps); give it with --token-file or ${TOKEN_VARIABLE} instead",
            file=sys.stderr,
        )
        return arguments.token
    return os.environ.get(TOKEN_VARIABLE) or None


def read_secret(path: str, option: str) -> str:
    """The secret in the file at `path` (its one line, spaces around it dropped). ValueError,
    naming `option`, if the file cannot be read, is empty, or others may read or write it."""
    try:
        with open(path, encoding="utf-8") as file:
            mode = os.fstat(file.fileno()).st_mode
            if mode & 0o077:
                raise ValueError(
                    f"{option} {path}: others on this machine may read or change it "
                    f"({stat.filemode(mode)}); make it yours alone: chmod 600 {path}"
                )
            text = file.read().strip()
    except (OSError, UnicodeDecodeError) as error:
        reason = error.strerror if isinstance(error, OSError) else "not UTF-8 text"
        raise ValueError(f"{option} {path}: {reason}") from None
    if not text:
        raise ValueError(f"{option} {path} is empty")
    if "\n" in text:
        raise ValueError(f"{option} {path} holds more than one line; the secret is one line")
    return text
