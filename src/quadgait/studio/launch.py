"""How does the studio get a robot? It starts the simulated one, or connects to a running one.

The simulated robot runs as its own process (`python -m quadgait robot`), so its 8 ms control
loop never waits on the web page, and the studio talks to it over the same TCP protocol as
to any robot. `run` is the `quadgait studio` command. A port asked for that is taken is refused
with an error naming it and its option: the studio never moves to another port unasked (a
page or a script would find something else on the port it was told).
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from quadgait import gait as gait_module
from quadgait import robots, stopping
from quadgait.link.protocol import DEFAULT_PORT

LISTENING = re.compile(r"listening on (\S+):(\d+)")
START_TIMEOUT = 60.0
"""Seconds to wait for the simulated robot to listen (MuJoCo compiles the model first)."""


def parse_address(text: str) -> tuple[str, int]:
    """'HOST:PORT' (or ':PORT', or 'PORT') -> (host, port)."""
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        raise ValueError(
            f"--robot must be HOST:PORT, e.g. 127.0.0.1:{DEFAULT_PORT}; got {text!r}"
        ) from None
    if not 0 < number < 65536:
        raise ValueError(f"--robot port must be 1 to 65535; got {number}")
    return host.strip("[]") or "127.0.0.1", number


def ensure_free(host: str, port: int, option: str) -> None:
    """Raise OSError naming `port` and the `option` that chose it if something listens there.

    The probe binds as the servers do (SO_REUSEADDR, as asyncio's servers on Linux), so a port
    left in TIME_WAIT by a studio just stopped counts as free. Port 0 is any free port.
    """
    if port == 0:
        return
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError:
            raise OSError(
                f"port {port} is in use (another studio or robot?): stop what uses it, or "
                f"choose another with {option}"
            ) from None


def _end_with_parent() -> None:
    """In the robot process (Linux): get SIGTERM when the studio's process dies, however.

    (Strictly, when the thread that started it ends: start the robot from a thread that lives
    as long as the studio, such as the main one.)
    """
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def check_simulated(model: str, gait: str | None) -> None:
    """Raise ValueError (the message `quadgait walk` gives) for a robot or gait that the
    simulated robot would refuse, before its process is started (seconds) to refuse it."""
    robot = robots.load(model)
    gait_module.resolve(gait or robot.default_gait, robot)


class SimulatedRobot:
    """A `quadgait robot` process on this machine, on loopback; `close` ends it."""

    def __init__(
        self,
        model: str = "ers210",
        gait: str | None = None,  # None: the robot's own (its file's default_gait)
        port: int = DEFAULT_PORT,
        gaits_dir: str = "robot-gaits",
        recordings_dir: str = "robot-recordings",
    ) -> None:
        self.output: list[str] = []
        check_simulated(model, gait)
        ensure_free("127.0.0.1", port, "--robot-port")
        self.process, self.port = self._start(model, gait, port, gaits_dir, recordings_dir)
        if self.process is None:
            output = "".join(self.output[-20:])
            if "address already in use" in output:  # taken between the check and the start
                ensure_free("127.0.0.1", port, "--robot-port")
            said = output.rpartition("quadgait: error: ")
            if said[1]:  # the robot's own clear message, for a check not made above
                raise ValueError(f"the simulated robot did not start: {said[2].strip()}")
            raise RuntimeError("the simulated robot did not start:\n" + output)
        self.host = "127.0.0.1"
        threading.Thread(target=self._drain, name="robot-output", daemon=True).start()

    def _start(self, model: str, gait: str | None, port: int, gaits_dir: str, recordings: str):
        command = [
            sys.executable, "-m", "quadgait", "robot", "--robot", model,
            "--host", "127.0.0.1", "--port", str(port), "--gaits-dir", str(Path(gaits_dir)),
            "--recordings-dir", str(Path(recordings)),
        ]  # fmt: skip
        if gait is not None:
            command += ["--gait", gait]
        process = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
            preexec_fn=_end_with_parent if sys.platform == "linux" else None,
            # On loopback and the studio's alone, it asks no token, whatever $QUADGAIT_TOKEN says.
            env={name: value for name, value in os.environ.items() if name != "QUADGAIT_TOKEN"},
        )
        deadline = time.monotonic() + START_TIMEOUT
        assert process.stdout is not None
        while time.monotonic() < deadline:
            line = process.stdout.readline()
            if not line:  # it exited
                process.wait()
                return None, 0
            self.output.append(line)
            found = LISTENING.search(line)
            if found:
                return process, int(found.group(2))
        process.kill()
        return None, 0

    def _drain(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            self.output.append(line)
            del self.output[:-200]

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def run(
    robot: str | None = None,
    port: int = 8080,
    host: str = "127.0.0.1",
    model: str | None = None,
    gait: str | None = None,
    robot_port: int = DEFAULT_PORT,
    gaits_dir: str = "robot-gaits",
    token: str | None = None,
    recordings_dir: str = "robot-recordings",
    secret: str | None = None,
    light: str = "full",
) -> None:
    """`quadgait studio`: serve the studio until Ctrl-C (and end the robot it started).

    `secret`: what the page asks of a browser; by default one is made up when `host` is beyond
    loopback (`quadgait.studio.gate`). `light`: how the 3D view is lit (`scene.LIGHTS`)."""
    from quadgait.studio.app import Studio
    from quadgait.studio.gate import check_secret, secret_note

    if secret is not None:
        check_secret(secret)  # before the robot's start is spent

    ensure_free(host, port, "--port")  # before the robot's start (seconds) is spent
    simulated = None
    if robot is None:
        model = model or "ers210"
        check_simulated(model, gait)  # a bad --model or --gait: one message, not a traceback
        print(f"starting the simulated {model} …", flush=True)
        simulated = SimulatedRobot(model, gait, robot_port, gaits_dir, recordings_dir)
        address = (simulated.host, simulated.port)
        print(f"simulated robot listening on {address[0]}:{address[1]}", flush=True)
    else:
        address = parse_address(robot)
    studio = None
    try:
        studio = Studio(
            *address, host=host, port=port, token=token, model=model, secret=secret, light=light
        )
        print(f"quadgait studio: open {studio.url} in a browser (Ctrl-C stops)", flush=True)
        if studio.secret is not None:
            print(secret_note(studio.host, secret is None), flush=True)
        while not stopping.wait(1.0):  # Ctrl-C or SIGTERM: stop (and end the robot started)
            if simulated is not None and simulated.process.poll() is not None:
                print("the simulated robot stopped:\n" + "".join(simulated.output[-10:]))
                break
    finally:
        if studio is not None:
            studio.close()
        if simulated is not None:
            simulated.close()
