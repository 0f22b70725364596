"""A stand-in for pigpiod, the Raspberry Pi's GPIO daemon, for tests of the Pupper backend.

It listens on loopback and speaks pigpiod's socket protocol to the real `pigpio` client
(pigpio.py `_pigpio_command`, `_pigpio_command_ext`; pigpio.c `pthSocketThreadHandler`):

* each command is 16 bytes, four little-endian uint32: the command number, p1, p2, p3; where p3
  is not 0, p3 bytes of extension follow (a script's text, a script's parameters as uint32);
* each reply is 16 bytes: the command, p1, p2 echoed and the result (an int32: negative is an
  error) in the last field; `script_status` (PROCP) replies 44 and then 44 bytes, the script's
  state and its ten parameters (int32);
* `pigpio.pi()` opens two connections: the command socket, and a notification socket on which
  it sends BR1 (read GPIO 0-31) and NOIB (make this socket a notification stream; the reply
  is its handle). `pi.stop()` sends NC on the notification socket, after which the daemon
  closes it, and closes the command socket.

It keeps each pin's PWM frequency, range and duty cycle, with the time of every duty-cycle
change and who made it; records every command with the times it arrived and was answered (what
a benchmark of round trips needs); and runs stored scripts in threads with real timing,
interpreting the part of pigpio's script language (abyz.me.uk/rpi/pigpio/pigs.html#Scripts)
listed in `_STEPS`: a script that uses anything else is refused when stored, as pigpiod refuses
an unknown command.

Simplified: PWM frequencies and ranges as pigpiod's default 5 µs sampling gives them; no
levels, modes or notifications (BR1 reads 0; NOIB's stream stays silent); a script's `mils`
and `mics` end early when it is stopped or deleted (pigpiod finishes them first). Its `tick`
starts 1 s before the 32-bit microsecond clock wraps, so scripts meet the wrap.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

COMMANDS = {
    5: "PWM",  # set_PWM_dutycycle(gpio, dutycycle)
    6: "PRS",  # set_PWM_range(gpio, range) -> the real range
    7: "PFS",  # set_PWM_frequency(gpio, frequency) -> the frequency set
    10: "BR1",  # read_bank_1() -> levels of GPIO 0-31
    16: "TICK",  # get_current_tick()
    21: "NC",  # notify_close(handle)
    22: "PRG",  # get_PWM_range(gpio)
    23: "PFG",  # get_PWM_frequency(gpio)
    38: "PROC",  # store_script(text) -> script id
    39: "PROCD",  # delete_script(id)
    40: "PROCR",  # run_script(id, params)
    41: "PROCS",  # stop_script(id)
    45: "PROCP",  # script_status(id) -> 44, then state and parameters
    83: "GDC",  # get_PWM_dutycycle(gpio)
    99: "NOIB",  # notify_open_in_band() -> handle
    117: "PROCU",  # update_script(id, params)
}
"""The commands this stand-in answers, by number (pigpio.py `_PI_CMD_*`); others get
PI_UNKNOWN_COMMAND."""

# pigpio's error numbers (pigpio.py)
PI_BAD_USER_GPIO = -2
PI_BAD_DUTYCYCLE = -8
PI_BAD_DUTYRANGE = -21
PI_BAD_SCRIPT_ID = -48
PI_BAD_SCRIPT_CMD = -55
PI_NO_SCRIPT_ROOM = -57
PI_TOO_MANY_PARAM = -61
PI_SCRIPT_NOT_READY = -62
PI_BAD_TAG = -63
PI_UNKNOWN_COMMAND = -88

# script states (pigpio.py PI_SCRIPT_*)
INITING, HALTED, RUNNING, WAITING, FAILED = range(5)

FREQUENCIES = (8000, 4000, 2000, 1600, 1000, 800, 500, 400, 320, 250, 200, 160, 100, 80, 50, 40,
               20, 10)  # fmt: skip
REAL_RANGES = (25, 50, 100, 125, 200, 250, 400, 500, 625, 800, 1000, 1250, 2000, 2500, 4000,
               5000, 10000, 20000)  # fmt: skip
"""pigpiod's PWM frequencies at 5 µs sampling, and each one's real range (pigpio.c pwmRealRange)."""
TICK_START = 2**32 - 1_000_000
"""µs: `tick` at the stand-in's start, 1 s before the clock wraps."""


def _int32(value: int) -> int:
    return (value + 2**31) % 2**32 - 2**31


@dataclass
class Command:
    """One command as it came over a socket, and what it was answered."""

    arrived: float  # time.monotonic() when its bytes (extension included) had all come
    replied: float  # when the reply had gone (0.0 until then)
    connection: int
    code: int
    p1: int
    p2: int
    p3: int
    extension: bytes
    result: int
    raw: bytes  # the bytes as they came: the 16-byte command and its extension
    reply: bytes  # the bytes sent back

    @property
    def name(self) -> str:
        return COMMANDS.get(self.code, f"#{self.code}")


@dataclass
class Pin:
    """One GPIO's PWM: pigpiod's defaults until a client changes them."""

    frequency: int = 800
    range: int = 255
    duty: int = 0
    changes: list[tuple[float, int, str]] = field(default_factory=list)
    """(time.monotonic(), duty cycle, who: "client" or "script N") for every duty-cycle set."""


@dataclass
class Script:
    """A stored script: its steps, state, parameters and variables, and its thread."""

    number: int
    steps: list[tuple[str, tuple]]
    state: int = INITING
    params: list[int] = field(default_factory=lambda: [0] * 10)
    variables: list[int] = field(default_factory=lambda: [0] * 150)
    request: str = "halt"  # "run", "halt" or "delete", as pigpiod's s->request
    runs: int = 0  # run requests so far
    wake: threading.Event = field(default_factory=threading.Event)  # ends a delay early
    thread: threading.Thread | None = None


# -- the script language --------------------------------------------------------------------------

_STEPS = {
    # name: operand kinds (x: a number, pN or vN; y: pN or vN; L: a tag)
    "LDA": "x", "LD": "yx", "STA": "y", "ADD": "x", "SUB": "x", "CMP": "x", "DCR": "y",
    "INR": "y", "JMP": "L", "JZ": "L", "JNZ": "L", "JM": "L", "JP": "L", "HALT": "",
    "MILS": "x", "MICS": "x", "TICK": "", "T": "", "PWM": "xx", "P": "xx",
}  # fmt: skip


def parse_script(text: str) -> list[tuple[str, tuple]] | int:
    """A script's steps, each (name, operands); an operand is ("n", value), ("p", index),
    ("v", index) or, for a jump, the step it goes to. A pigpio error number if it is not one."""
    words = text.split()
    steps: list[tuple[str, tuple]] = []
    tags: dict[int, int] = {}
    index = 0
    while index < len(words):
        name = words[index].upper()
        index += 1
        if name == "TAG":
            tags[int(words[index], 0)] = len(steps)
            index += 1
            continue
        kinds = _STEPS.get(name)
        if kinds is None or index + len(kinds) > len(words):
            return PI_BAD_SCRIPT_CMD
        operands = []
        for kind, word in zip(kinds, words[index : index + len(kinds)], strict=True):
            register = word[0].lower() in "pv" and word[1:].isdigit()
            if kind == "y" and not register:
                return PI_BAD_SCRIPT_CMD
            if register:
                operands.append((word[0].lower(), int(word[1:])))
            else:
                try:
                    operands.append(("n", int(word, 0)))
                except ValueError:
                    return PI_BAD_SCRIPT_CMD
        index += len(kinds)
        steps.append((name, tuple(operands)))
    for position, (name, operands) in enumerate(steps):
        if name.startswith("J"):
            tag = operands[0][1]
            if tag not in tags:
                return PI_BAD_TAG
            steps[position] = (name, (tags[tag],))
    return steps


# -- the daemon ------------------------------------------------------------------------------------


class StandInPigpiod:
    """pigpiod on 127.0.0.1:`port` (0: a free one; `port` says which). Use as a context manager,
    or `start` and `stop`.

    `realtime`: answer at real-time priority where the system allows it (SCHED_FIFO), as a
    loaded machine would otherwise delay the replies far beyond what pigpiod, a C daemon, ever
    takes (a browser beside it starved the stand-in for over 100 ms, and the robot's watchdog
    rightly fired)."""

    def __init__(self, port: int = 0, realtime: bool = False) -> None:
        self.realtime = realtime
        self._listener = socket.create_server(("127.0.0.1", port))
        self.port = self._listener.getsockname()[1]
        self.commands: list[Command] = []
        self.pins: dict[int, Pin] = {}
        self.scripts: dict[int, Script] = {}
        self.changed = threading.Condition()  # notified on every command and pin change
        self._connections: list[socket.socket] = []
        self._threads: list[threading.Thread] = []
        self._started = time.monotonic()
        self._handles = 0

    def __enter__(self) -> StandInPigpiod:
        self.start()
        return self

    def __exit__(self, *_) -> None:
        self.stop()

    def start(self) -> None:
        self._spawn(self._accept, "pigpiod-accept")

    def stop(self) -> None:
        _hang_up(self._listener)  # (a close alone does not wake a thread blocked on it)
        with self.changed:
            scripts = list(self.scripts.values())
            connections = list(self._connections)
        for script in scripts:
            self._end(script, "delete")
        for connection in connections:
            _hang_up(connection)
        for thread in self._threads:
            thread.join(timeout=2.0)

    # -- what tests look at ----------------------------------------------------------------

    def duty(self, pin: int) -> int:
        with self.changed:
            return self.pin(pin).duty

    def pin(self, pin: int) -> Pin:
        return self.pins.setdefault(pin, Pin())

    def named(self, *names: str) -> list[Command]:
        """The commands of these names so far, in order."""
        with self.changed:
            return [command for command in self.commands if command.name in names]

    def wait_for(self, condition: Callable[[], bool], timeout: float) -> bool:
        """Wait until `condition()` (called under the lock) holds; False after `timeout` s."""
        with self.changed:
            return self.changed.wait_for(condition, timeout)

    # -- connections -------------------------------------------------------------------------

    def _spawn(self, target, name: str, *arguments) -> threading.Thread:
        thread = threading.Thread(target=target, args=arguments, name=name, daemon=True)
        self._threads.append(thread)
        thread.start()
        return thread

    def _accept(self) -> None:
        number = 0
        while True:
            try:
                connection, _ = self._listener.accept()
            except OSError:
                return  # stopped
            connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self.changed:
                self._connections.append(connection)
            self._spawn(self._serve, f"pigpiod-connection-{number}", connection, number)
            number += 1

    def _serve(self, connection: socket.socket, number: int) -> None:
        if self.realtime and hasattr(os, "sched_setscheduler"):
            with contextlib.suppress(OSError):  # (this thread only, on Linux)
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(20))
        try:
            while True:
                header = _receive(connection, 16)
                if header is None:
                    return
                code, p1, p2, p3 = struct.unpack("<IIII", header)
                extension = _receive(connection, p3) if p3 else b""
                if extension is None:
                    return
                arrived = time.monotonic()
                result, data = self._do(code, p1, p2, extension)
                reply = struct.pack("<IIIi", code, p1, p2, result) + data
                command = Command(
                    arrived=arrived,
                    replied=0.0,
                    connection=number,
                    code=code,
                    p1=p1,
                    p2=p2,
                    p3=p3,
                    extension=extension,
                    result=result,
                    raw=header + extension,
                    reply=reply,
                )
                with self.changed:  # recorded before the client can go on
                    self.commands.append(command)
                    self.changed.notify_all()
                connection.sendall(reply)
                command.replied = time.monotonic()
                if code == 21:  # NC: pigpiod closes the notification stream
                    return
        except OSError:
            return  # the client went away (a killed process resets the connection)
        finally:
            connection.close()

    def _do(self, code: int, p1: int, p2: int, extension: bytes) -> tuple[int, bytes]:
        """The result of one command (and the data that follows the reply)."""
        name = COMMANDS.get(code)
        if name == "PWM":
            return self._set_duty(p1, p2, "client"), b""
        if name in ("PRS", "PFS", "PRG", "PFG", "GDC"):
            if p1 > 31:
                return PI_BAD_USER_GPIO, b""
            with self.changed:
                pin = self.pin(p1)
                if name == "PFS":
                    pin.frequency = min(FREQUENCIES, key=lambda f: abs(f - p2))
                    return pin.frequency, b""
                if name == "PRS":
                    if not 25 <= p2 <= 40000:
                        return PI_BAD_DUTYRANGE, b""
                    pin.range = p2
                    return REAL_RANGES[FREQUENCIES.index(pin.frequency)], b""
                return {"PRG": pin.range, "PFG": pin.frequency, "GDC": pin.duty}[name], b""
        if name == "TICK":
            return self._tick(), b""
        if name == "BR1":
            return 0, b""
        if name == "NOIB":
            self._handles += 1
            return self._handles - 1, b""
        if name == "NC":
            return 0, b""
        if name == "PROC":
            return self._store(extension.decode("latin-1")), b""
        if name in ("PROCR", "PROCU", "PROCS", "PROCD", "PROCP"):
            return self._script_command(name, p1, extension)
        return PI_UNKNOWN_COMMAND, b""

    def _set_duty(self, gpio: int, duty: int, who: str) -> int:
        if gpio > 31:
            return PI_BAD_USER_GPIO
        with self.changed:
            pin = self.pin(gpio)
            if duty > pin.range:
                return PI_BAD_DUTYCYCLE
            pin.duty = duty
            pin.changes.append((time.monotonic(), duty, who))
            self.changed.notify_all()
        return 0

    def _tick(self) -> int:
        """pigpiod's microsecond clock, an int32 as a script sees it (the client: its uint32)."""
        return _int32(TICK_START + round((time.monotonic() - self._started) * 1e6))

    # -- scripts -----------------------------------------------------------------------------

    def _store(self, text: str) -> int:
        steps = parse_script(text)
        if isinstance(steps, int):
            return steps
        with self.changed:
            free = [number for number in range(32) if number not in self.scripts]
            if not free:
                return PI_NO_SCRIPT_ROOM
            script = Script(free[0], steps)
            self.scripts[script.number] = script
        script.thread = self._spawn(self._script_thread, f"pigpiod-script-{script.number}", script)
        return script.number

    def _script_command(self, name: str, number: int, extension: bytes) -> tuple[int, bytes]:
        with self.changed:
            script = self.scripts.get(number)
            if script is None:
                return PI_BAD_SCRIPT_ID, b""
            if name == "PROCP":
                data = struct.pack("<11i", script.state, *script.params)
                return len(data), data
            if name in ("PROCR", "PROCU"):
                if len(extension) > 40:
                    return PI_TOO_MANY_PARAM, b""
                if name == "PROCR" and script.state == INITING:
                    return PI_SCRIPT_NOT_READY, b""
                values = struct.unpack(f"<{len(extension) // 4}I", extension)
                script.params[: len(values)] = [_int32(value) for value in values]
                if name == "PROCR":
                    script.request, script.runs = "run", script.runs + 1
                    script.wake.clear()
                self.changed.notify_all()
                return 0, b""
        self._end(script, "halt" if name == "PROCS" else "delete")
        return 0, b""

    def _end(self, script: Script, request: str) -> None:
        with self.changed:
            script.request = request
            script.wake.set()
            self.changed.notify_all()
        if request == "delete":
            if script.thread is not None and script.thread is not threading.current_thread():
                script.thread.join(timeout=2.0)
            with self.changed:
                self.scripts.pop(script.number, None)

    def _script_thread(self, script: Script) -> None:
        """pigpio.c `pthScript`: wait for a run request, run to the end (or a stop), again."""
        done = 0
        while True:
            with self.changed:
                script.state = HALTED
                self.changed.notify_all()
                while script.request != "delete" and script.runs == done:
                    self.changed.wait()
                if script.request == "delete":
                    return
                done = script.runs
                script.state = RUNNING
            self._run(script)

    def _run(self, script: Script) -> None:
        accumulator = flags = counter = 0

        def value(operand: tuple[str, int]) -> int:
            kind, number = operand
            if kind == "p":
                return script.params[number]
            return script.variables[number] if kind == "v" else number

        def store(operand: tuple[str, int], number: int) -> None:
            registers = script.params if operand[0] == "p" else script.variables
            registers[operand[1]] = _int32(number)

        while counter < len(script.steps) and script.request == "run":
            name, operands = script.steps[counter]
            counter += 1
            x = value(operands[-1]) if operands and not name.startswith("J") else 0
            if name in ("JMP", "JZ", "JNZ", "JM", "JP"):
                jump = {"JMP": True, "JZ": flags == 0, "JNZ": flags != 0}.get(name)
                if jump is None:
                    jump = flags < 0 if name == "JM" else flags >= 0
                if jump:
                    counter = operands[0]
            elif name == "LDA":
                accumulator = x
            elif name == "LD":
                store(operands[0], x)
            elif name == "STA":
                store(operands[0], accumulator)
            elif name in ("ADD", "SUB"):
                accumulator = flags = _int32(accumulator + (x if name == "ADD" else -x))
            elif name == "CMP":
                flags = _int32(accumulator - x)
            elif name in ("DCR", "INR"):
                store(operands[0], value(operands[0]) + (1 if name == "INR" else -1))
                flags = value(operands[0])
            elif name == "HALT":
                break
            else:  # a pigpio command: its result goes to A and F
                if name in ("MILS", "MICS"):
                    script.wake.wait(x / (1e3 if name == "MILS" else 1e6))
                    result = 0
                elif name in ("TICK", "T"):
                    result = self._tick()
                else:  # PWM, P
                    result = self._set_duty(value(operands[0]), x, f"script {script.number}")
                accumulator = flags = result


def _receive(connection: socket.socket, size: int) -> bytes | None:
    """Exactly `size` bytes, or None when the client closed the connection first."""
    data = b""
    while len(data) < size:
        chunk = connection.recv(size - len(data))
        if not chunk:
            return None
        data += chunk
    return data


def _hang_up(connection: socket.socket) -> None:
    with contextlib.suppress(OSError):  # not connected (any more)
        connection.shutdown(socket.SHUT_RDWR)
    connection.close()


# -- in a process of its own ---------------------------------------------------------------------


@dataclass(frozen=True)
class Logged:
    """One command as `StandInPigpiodProcess` logged it."""

    name: str
    p1: int
    p2: int


class StandInPigpiodProcess:
    """The stand-in in a process of its own, at real-time priority where allowed: its replies
    then never wait for this process's interpreter lock (a test that drives a browser holds it
    for tens of ms at a time, decoding pictures and messages, and a real pigpiod, a C daemon,
    answers in microseconds). Its commands are read when it stops (`named`, after the `with`)."""

    def __init__(self, log: Path) -> None:
        self.log = Path(log)
        self.port = 0
        self._process: subprocess.Popen | None = None
        self._commands: list[Logged] | None = None

    def __enter__(self) -> StandInPigpiodProcess:
        self._process = subprocess.Popen(
            [sys.executable, __file__, str(self.log)], stdout=subprocess.PIPE, text=True
        )
        line = self._process.stdout.readline()
        if not line.startswith("port "):
            raise RuntimeError(f"the stand-in pigpiod did not start: {line!r}")
        self.port = int(line.split()[1])
        return self

    def __exit__(self, *_) -> None:
        self.stop()

    def stop(self) -> None:
        if self._process is not None and self._process.poll() is None:
            self._process.send_signal(signal.SIGTERM)
            self._process.wait(timeout=30)

    def named(self, *names: str) -> list[Logged]:
        """The commands of these names, in order (once stopped)."""
        if self._commands is None:
            self.stop()
            self._commands = [Logged(*entry) for entry in json.loads(self.log.read_text())]
        return [command for command in self._commands if command.name in names]


def _serve_alone(log: str) -> None:
    daemon = StandInPigpiod(realtime=True)
    stopped = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stopped.set())
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # (the test's Ctrl-C is for the robot)
    daemon.start()
    print(f"port {daemon.port}", flush=True)
    while not stopped.wait(0.2):
        pass
    daemon.stop()
    with daemon.changed:
        logged = [[command.name, command.p1, command.p2] for command in daemon.commands]
    Path(log).write_text(json.dumps(logged))


if __name__ == "__main__":
    _serve_alone(sys.argv[1])
