"""How does a program drive the robot? A Python client with a method per message.

    from quadgait.link import RobotClient
    with RobotClient("127.0.0.1", 7710) as robot:
        robot.set_gait(beta=0.45)
        robot.set_command(vx=0.1)
        robot.subscribe(20)
        for message in robot.telemetry(limit=10):
            print(message["frame"], message["applied"])

Each method sends one request and waits for its reply; a refused request raises `RobotError`
with the robot's code, message and field. A background thread reads the connection, so
telemetry keeps arriving (into a bounded queue, oldest dropped) while you do other things.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import queue
import socket
import threading
from collections.abc import Iterator
from typing import Any

from quadgait.link.protocol import DEFAULT_PORT

SERVO_STEP_TIMEOUT = 30.0
"""s a servo calibration step may take to reply: the moves at the joints' speed limits, a few
seconds, with room for a slow link."""


class RobotError(RuntimeError):
    """The robot refused a request."""

    def __init__(self, code: str, message: str, field: str | None = None) -> None:
        super().__init__(f"{code}: {message}" + (f" (field {field})" if field else ""))
        self.code, self.message, self.field = code, message, field


class RobotClient:
    """A connection to a quadgait robot (simulated or real)."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        token: str | None = None,
        timeout: float = 5.0,
        name: str = "python",
    ) -> None:
        self.timeout = timeout
        self._socket = socket.create_connection((host, port), timeout=timeout)
        self._socket.settimeout(None)
        self._file = self._socket.makefile("rb")
        self._ids = itertools.count(1)
        self._waiting: dict[int, queue.SimpleQueue] = {}
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()  # one whole line at a time from any thread
        self._telemetry: queue.Queue = queue.Queue(maxsize=256)
        self._closed = threading.Event()
        self._disconnected = threading.Event()
        self._reader = threading.Thread(target=self._read, name="robot-client", daemon=True)
        self._reader.start()
        fields: dict[str, Any] = {"version": 1, "client": name}
        if token is not None:
            fields["token"] = token
        self.info = self.request("hello", **fields)

    def __enter__(self) -> RobotClient:
        return self

    def __exit__(self, *exception: object) -> None:
        self.close()

    def close(self) -> None:
        self._closed.set()
        with contextlib.suppress(OSError):
            self._socket.shutdown(socket.SHUT_RDWR)
        self._socket.close()

    # -- the messages ----------------------------------------------------------------------------

    def request(self, kind: str, timeout: float | None = None, **fields: Any) -> dict[str, Any]:
        """Send one request and return its result (waiting `timeout` s, by default the
        client's); raises `RobotError` if refused."""
        if self._disconnected.is_set():
            raise ConnectionError("the robot closed the connection")
        request_id = next(self._ids)
        answer: queue.SimpleQueue = queue.SimpleQueue()
        with self._lock:
            self._waiting[request_id] = answer
        line = json.dumps({"type": kind, "id": request_id, **fields}, allow_nan=False) + "\n"
        try:
            with self._send_lock:
                self._socket.sendall(line.encode())
        except OSError:
            with self._lock:
                self._waiting.pop(request_id, None)
            raise ConnectionError("the robot closed the connection") from None
        try:
            reply = answer.get(timeout=timeout or self.timeout)
        except queue.Empty:
            raise TimeoutError(f"no reply to {kind} within {timeout or self.timeout:g} s") from None
        finally:
            with self._lock:
                self._waiting.pop(request_id, None)
        if reply is None:
            raise ConnectionError("the robot closed the connection")
        if not reply.get("ok"):
            error = reply.get("error", {})
            raise RobotError(error.get("code", "?"), error.get("message", ""), error.get("field"))
        return reply["result"]

    def set_gait(self, **changes: Any) -> dict[str, Any]:
        """Change some gait parameters (names or the paper's symbols: beta=0.45, FH=0.11)."""
        return self.request("set_gait", gait=changes)

    def set_command(self, vx: float = 0.0, vy: float = 0.0, wz: float = 0.0) -> dict[str, Any]:
        return self.request("set_command", vx=vx, vy=vy, wz=wz)

    def get_state(self) -> dict[str, Any]:
        return self.request("get_state")

    def subscribe(self, rate: float) -> dict[str, Any]:
        """Telemetry at `rate` Hz (0 stops it); read it with `telemetry()`."""
        return self.request("subscribe", rate=rate)

    def save_gait(self, name: str) -> dict[str, Any]:
        return self.request("save_gait", name=name)

    def load_gait(self, name: str) -> dict[str, Any]:
        return self.request("load_gait", name=name)

    def set_calibration(self, calibration: dict[str, Any]) -> dict[str, Any]:
        """Use this odometry calibration (`quadgait.calibration`'s fields) from the next frame."""
        return self.request("set_calibration", calibration=calibration)

    def get_calibration(self) -> dict[str, Any]:
        return self.request("get_calibration")

    def start_recording(self, name: str | None = None) -> dict[str, Any]:
        """Record every frame to the robot's recordings directory (`name`.mcap; by default
        the date and time); the reply's `recording` gives the file."""
        return self.request("start_recording", **({"name": name} if name else {}))

    def stop_recording(self) -> dict[str, Any]:
        """Finish the recording; the reply's `recording` says frames written and dropped."""
        return self.request("stop_recording")

    def get_step_limits(self) -> dict[str, Any]:
        """The step limits the robot walks with now (docs/protocol.md): each leg's longest step
        by direction of travel, the largest command in each named direction, the gait they
        run with, whether they are its own (`final`) and their `step_limits_id`."""
        return self.request("get_step_limits")

    def list_gaits(self) -> dict[str, Any]:
        """Names of the gaits saved on the robot (`saved`) and shipped with it (`shipped`)."""
        return self.request("list_gaits")

    def play_motion(
        self, name: str | None = None, motion: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """Play a fixed motion: a shipped one by `name` (`list_motions`) or a motion file's
        content (`motion`, the mapping a motion YAML file holds). Walking finishes its stride
        first; while the motion plays, `set_command` is refused (`motion_playing`). Progress
        arrives in telemetry's `motion`."""
        if (name is None) == (motion is None):
            raise ValueError("give either name or motion")
        return self.request(
            "play_motion", **({"name": name} if name is not None else {"motion": motion})
        )

    def stop_motion(self) -> dict[str, Any]:
        """Stop the motion in progress: the robot goes to its gait's standing pose, then walks
        on its next command. The reply's `stopped` names the motion, or is None."""
        return self.request("stop_motion")

    def list_motions(self) -> dict[str, Any]:
        """The motions shipped for the robot: `motions`, each `{"name", "seconds", "poses",
        "description"}`."""
        return self.request("list_motions")

    def calibrate_servos(self, action: str, **fields: Any) -> dict[str, Any]:
        """One step of a real robot's servo calibration (docs/protocol.md): `start` (the
        robot stops walking and moves to the reference pose: lift it first), `nudge` or
        `offset` (`degrees`), `test`, `confirm` (`as_expected`), `next`, `back`, `save`
        (write the file, stand, compare the paws), `cancel`, `status`. The reply comes when
        the servos have moved (seconds); its `calibration` is where the guide is."""
        return self.request(
            "calibrate_servos",
            timeout=max(self.timeout, SERVO_STEP_TIMEOUT),
            action=action,
            **fields,
        )

    @property
    def connected(self) -> bool:
        return not self._disconnected.is_set()

    def stop(self) -> dict[str, Any]:
        return self.request("stop")

    def reset(self) -> dict[str, Any]:
        return self.request("reset")

    def telemetry(self, limit: int | None = None, timeout: float | None = None) -> Iterator[dict]:
        """Telemetry messages as they arrive (up to `limit`; `timeout` s for each)."""
        count = 0
        while limit is None or count < limit:
            try:
                message = self._telemetry.get(timeout=timeout or self.timeout)
            except queue.Empty:
                return
            if message is None:
                return
            count += 1
            yield message

    # -- the reader ------------------------------------------------------------------------------

    def _read(self) -> None:
        try:
            for line in self._file:
                message = json.loads(line)
                if message.get("type") == "telemetry":
                    if self._telemetry.full():
                        with contextlib.suppress(queue.Empty):
                            self._telemetry.get_nowait()
                    self._telemetry.put_nowait(message)
                    continue
                with self._lock:
                    waiting = self._waiting.get(message.get("id"))
                if waiting is not None:
                    waiting.put(message)
        except (OSError, ValueError):
            pass
        finally:
            self._disconnected.set()
            with self._lock:
                for waiting in self._waiting.values():
                    waiting.put(None)
            with contextlib.suppress(queue.Full):
                self._telemetry.put_nowait(None)
