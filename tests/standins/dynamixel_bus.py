"""A stand-in Dynamixel bus: X-series servos behind a pseudo-terminal, for the real dynamixel_sdk.

`DynamixelBus` opens a pseudo-terminal (`os.openpty`); the SDK's PortHandler opens its other
end, `bus.path`, as it would /dev/ttyUSB0. A thread reads the Protocol 2.0 instruction packets
the SDK writes and answers with status packets, byte for byte as servos do (ROBOTIS e-manual,
Protocol 2.0, https://emanual.robotis.com/docs/en/dxl/protocol2/): header FF FF FD 00, id,
length, instruction, parameters, CRC-16 (polynomial 0x8005), byte stuffing of FF FF FD.

Instructions: PING, READ, WRITE, SYNC_READ, SYNC_WRITE (what `DynamixelServos` uses); any
other is answered with an Instruction Error. Each servo has a control table (`Servo`) at the
X-series addresses, and behaves simply:

* with torque on, its present position moves toward its goal at `speed` (default the
  XM430-W350's no-load speed at 12 V, 46 rev/min), and reports that velocity; present current
  is whatever a test sets (`Servo.current`);
* EEPROM (addresses below 64) is writable only with torque off; present values are read-only
  (Access Error);
* its Bus Watchdog (98) works as the e-manual's Bus Watchdog(98) section says, in real time:
  with torque on and 1..127 (× 20 ms) set, when no instruction packet reaches the servo for
  longer than that, it stops where it is (goal := present position; torque stays on; Profile
  Velocity and Acceleration 0), the watchdog reads -1, and goal writes (Goal PWM, Current,
  Velocity, Position) fail with a Data Range Error until 0 is written to it. "Reaches the
  servo" here: a packet with its id or the broadcast id.

Simplified: a pseudo-terminal takes any baud rate and sends at memory speed, so no byte takes
its wire time; servos answer at once (a Return Delay Time of 0, not the factory 250 × 2 µs).

Every packet, both ways, is kept in `packets` with the time the stand-in read it whole or
wrote it (`time.monotonic()`): for byte-for-byte checks, and to time a frame's traffic.
"""

from __future__ import annotations

import fcntl
import os
import select
import termios
import threading
import time
import tty
from dataclasses import dataclass

HEADER = b"\xff\xff\xfd\x00"
BROADCAST = 0xFE
PING, READ, WRITE, STATUS, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x55, 0x82, 0x83
INSTRUCTION_ERROR, CRC_ERROR, DATA_RANGE_ERROR, ACCESS_ERROR = 0x02, 0x03, 0x04, 0x07

# X-series control table (e-manual, XM430-W350 "Control Table"): address, size.
MODEL_NUMBER, FIRMWARE_VERSION, ID, BAUD_RATE, RETURN_DELAY_TIME = 0, 6, 7, 8, 9
OPERATING_MODE, SHUTDOWN, TORQUE_ENABLE, BUS_WATCHDOG = 11, 63, 64, 98
GOAL_PWM, GOAL_CURRENT, GOAL_VELOCITY = 100, 102, 104
PROFILE_ACCELERATION, PROFILE_VELOCITY, GOAL_POSITION = 108, 112, 116
PRESENT_CURRENT, PRESENT_VELOCITY, PRESENT_POSITION = 126, 128, 132
EEPROM_END = 64
READ_ONLY = (range(0, 7), range(69, 71), range(120, 148))
GOALS = (range(100, 108), range(116, 120))  # read-only after the bus watchdog fires
TABLE_SIZE = 662
WATCHDOG_UNIT = 0.020  # s
LATE = 0.050
"""s: a look at the bus this long after the last is the stand-in's own lateness (`_run`)."""
VELOCITY_UNIT = 0.229 / 60 * 4096  # ticks/s per unit of Present Velocity (0.229 rev/min)
NO_LOAD_SPEED = 46 / 60 * 4096  # ticks/s: XM430-W350, 46 rev/min at 12 V


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005 if crc & 0x8000 else crc << 1) & 0xFFFF
        table.append(crc)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """Protocol 2.0's CRC-16 (polynomial 0x8005, initial 0, not reflected), as the SDK's
    updateCRC computes it over a packet from its header to its last parameter."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Byte stuffing of instruction + parameters: FF FF FD becomes FF FF FD FD."""
    out = bytearray()
    for index, byte in enumerate(body):
        out.append(byte)
        if byte == 0xFD and body[max(0, index - 2) : index] == b"\xff\xff":
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    return body.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")


def packet(ident: int, instruction: int, params: bytes = b"", error: int | None = None) -> bytes:
    """A whole packet as on the wire: an instruction packet, or a status packet (`error`)."""
    body = bytes([instruction]) + (bytes([error]) if error is not None else b"") + params
    body = stuff(body)
    head = HEADER + bytes([ident]) + (len(body) + 2).to_bytes(2, "little")
    return head + body + crc16(head + body).to_bytes(2, "little")


@dataclass(frozen=True)
class Packet:
    """One packet on the bus: `raw` as on the wire, the rest decoded (`params` unstuffed;
    `error` for a status packet). `time`: when the stand-in read it whole or wrote it."""

    time: float
    raw: bytes
    sender: str  # "host" or "servo"
    id: int
    instruction: int
    params: bytes
    error: int | None = None

    @property
    def address(self) -> int:
        return int.from_bytes(self.params[0:2], "little")

    def sync_values(self) -> dict[int, int]:
        """A SYNC_WRITE's values by servo id (little-endian, unsigned)."""
        size = int.from_bytes(self.params[2:4], "little")
        data = self.params[4:]
        return {
            data[i]: int.from_bytes(data[i + 1 : i + 1 + size], "little")
            for i in range(0, len(data), 1 + size)
        }


class Servo:
    """One X-series servo's control table and behaviour (this module's docstring)."""

    def __init__(self, ident: int, model: int, position: int, speed: float) -> None:
        self.table = bytearray(TABLE_SIZE)
        self._set(MODEL_NUMBER, 2, model)
        self._set(FIRMWARE_VERSION, 1, 46)
        self._set(ID, 1, ident)
        self._set(BAUD_RATE, 1, 3)  # 1 Mbps
        self._set(OPERATING_MODE, 1, 3)  # position control (factory default)
        self._set(SHUTDOWN, 1, 52)  # overload, electrical shock, overheating (default)
        self._set(68, 1, 2)  # Status Return Level: answer every instruction
        self._set(48, 4, 4095)  # Max Position Limit
        self.id = ident
        self.speed = speed
        self.heard_at = time.monotonic()
        self.watchdog_fired_at: float | None = None
        self._exact = float(position)
        self._advanced_at = self.heard_at
        self.position = position
        self.goal = position

    # The fields tests look at, as ints.
    torque = property(lambda self: self._get(TORQUE_ENABLE, 1))
    mode = property(lambda self: self._get(OPERATING_MODE, 1))
    watchdog = property(lambda self: self._get(BUS_WATCHDOG, 1, signed=True))
    goal = property(
        lambda self: self._get(GOAL_POSITION, 4, signed=True),
        lambda self, ticks: self._set(GOAL_POSITION, 4, ticks),
    )
    current = property(
        lambda self: self._get(PRESENT_CURRENT, 2, signed=True),
        lambda self, units: self._set(PRESENT_CURRENT, 2, units),
    )
    velocity = property(
        lambda self: self._get(PRESENT_VELOCITY, 4, signed=True),
        lambda self, units: self._set(PRESENT_VELOCITY, 4, units),
    )

    @property
    def position(self) -> int:
        return self._get(PRESENT_POSITION, 4, signed=True)

    @position.setter
    def position(self, ticks: int) -> None:
        self._exact = float(ticks)
        self._set(PRESENT_POSITION, 4, ticks)

    def read(self, address: int, size: int) -> tuple[int, bytes]:
        if address + size > TABLE_SIZE:
            return ACCESS_ERROR, b""
        return 0, bytes(self.table[address : address + size])

    def write(self, address: int, data: bytes) -> int:
        """Apply a write; the status packet's error (0: none)."""
        touched = range(address, address + len(data))
        if address + len(data) > TABLE_SIZE or any(_overlap(touched, r) for r in READ_ONLY):
            return ACCESS_ERROR
        if address < EEPROM_END and self.torque:
            return ACCESS_ERROR  # the EEPROM is locked while torque is on
        if self.watchdog == -1 and any(_overlap(touched, r) for r in GOALS):
            return DATA_RANGE_ERROR  # goals are read-only until the watchdog is cleared
        if address == BUS_WATCHDOG and not 0 <= data[0] <= 127:
            return DATA_RANGE_ERROR
        if address == TORQUE_ENABLE and data[0] > 1:
            return DATA_RANGE_ERROR
        self.table[address : address + len(data)] = data
        return 0

    def advance(self, now: float) -> None:
        """Time passes: with torque on the position moves toward the goal at `speed`; then the
        bus watchdog looks at how long ago the servo last heard a packet."""
        elapsed, self._advanced_at = now - self._advanced_at, now
        if self.torque and elapsed > 0:
            step = self.speed * elapsed
            moved = max(-step, min(step, self.goal - self._exact))
            self._exact += moved
            self._set(PRESENT_POSITION, 4, round(self._exact))
            self._set(PRESENT_VELOCITY, 4, round(moved / elapsed / VELOCITY_UNIT))
        units = self.watchdog
        if self.torque and 1 <= units <= 127 and now - self.heard_at > units * WATCHDOG_UNIT:
            # "the DYNAMIXEL will stop ... Profile Acceleration(108) and Profile Velocity(112)
            # are applied as '0'"; Bus Watchdog(98) becomes -1. Torque stays on: it holds here.
            self._exact = float(self.position)
            self.goal = self.position
            self._set(PROFILE_VELOCITY, 4, 0)
            self._set(PROFILE_ACCELERATION, 4, 0)
            self._set(PRESENT_VELOCITY, 4, 0)
            self._set(BUS_WATCHDOG, 1, -1)
            self.watchdog_fired_at = now

    def _get(self, address: int, size: int, signed: bool = False) -> int:
        return int.from_bytes(self.table[address : address + size], "little", signed=signed)

    def _set(self, address: int, size: int, value: int) -> None:
        self.table[address : address + size] = (value % (1 << (8 * size))).to_bytes(size, "little")


def _overlap(one: range, other: range) -> bool:
    return one.start < other.stop and other.start < one.stop


class DynamixelBus:
    """X-series servos with these `ids` behind a pseudo-terminal at `path` (this module's
    docstring). `positions`: each servo's present position at the start, ticks (2048)."""

    def __init__(
        self,
        ids,
        model: int = 1020,
        positions: dict[int, int] | None = None,
        speed: float = NO_LOAD_SPEED,
    ) -> None:
        positions = positions or {}
        self.servos = {i: Servo(i, model, positions.get(i, 2048), speed) for i in ids}
        self.packets: list[Packet] = []
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: bytes pass as they are
        self.path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._busy = threading.Lock()  # held while a chunk of bytes is read and answered
        self._thread = threading.Thread(target=self._run, name="dynamixel-bus", daemon=True)
        self._thread.start()

    def __enter__(self) -> DynamixelBus:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        os.close(self._master)
        os.close(self._slave)

    def settle(self, timeout: float = 5.0) -> None:
        """Wait until every byte written to the bus so far has been read and answered."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._busy:
                pending = int.from_bytes(
                    fcntl.ioctl(self._master, termios.FIONREAD, b"\0\0\0\0"), "little"
                )
                if not pending:
                    return
            time.sleep(0.001)
        raise TimeoutError("the stand-in bus did not catch up")

    def sent(self, instruction: int | None = None, address: int | None = None) -> list[Packet]:
        """The host's packets so far, of this instruction (and address) if given."""
        return [
            p
            for p in list(self.packets)
            if p.sender == "host"
            and (instruction is None or p.instruction == instruction)
            and (address is None or p.address == address)
        ]

    # -- inside ----------------------------------------------------------------------------

    def _run(self) -> None:
        buffer = bytearray()
        looked = time.monotonic()
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.002)
            with self._busy:
                now = time.monotonic()
                # This thread looks every 2 ms; on a loaded machine it may not run for longer
                # than a watchdog's time while the host goes on writing. Packets found waiting
                # then came at some moment it did not see: they are heard before the watchdog
                # looks, so that the stand-in's own lateness is not taken for the host's
                # silence (a real servo hears each packet as it comes).
                late, looked = now - looked > LATE, now
                if not (late and ready):
                    self._advance(now)  # first: a watchdog that ran out before this packet
                if ready:
                    try:
                        buffer += os.read(self._master, 4096)
                    except OSError:
                        continue
                while (raw := _take_packet(buffer)) is not None:
                    self._handle(raw, now)
                if late and ready:
                    self._advance(now)

    def _advance(self, now: float) -> None:
        for servo in self.servos.values():
            servo.advance(now)

    def _handle(self, raw: bytes, now: float) -> None:
        ident, instruction, params = raw[4], raw[7], unstuff(raw[8:-2])
        self.packets.append(Packet(now, raw, "host", ident, instruction, params))
        for servo in self.servos.values():
            if ident in (servo.id, BROADCAST):
                servo.heard_at = now
        if crc16(raw[:-2]) != int.from_bytes(raw[-2:], "little"):
            self._answer([ident], CRC_ERROR)
            return
        if instruction == PING:
            self._answer(sorted(self.servos) if ident == BROADCAST else [ident], 0, ping=True)
        elif instruction == READ:
            address, size = _words(params, 2)
            self._answer([ident], None, read=(address, size))
        elif instruction == WRITE:
            address = _words(params, 1)[0]
            if ident in self.servos:
                self._answer([ident], self.servos[ident].write(address, params[2:]))
        elif instruction == SYNC_READ:
            address, size = _words(params, 2)
            self._answer(list(params[4:]), None, read=(address, size), broadcast=True)
        elif instruction == SYNC_WRITE:
            address, size = _words(params, 2)
            data = params[4:]
            for i in range(0, len(data) - size, 1 + size):  # id, then `size` bytes
                if data[i] in self.servos:
                    self.servos[data[i]].write(address, data[i + 1 : i + 1 + size])
        else:
            self._answer([ident], INSTRUCTION_ERROR)

    def _answer(self, ids, error, ping=False, read=None, broadcast=False) -> None:
        """Status packets from each of `ids` on the bus, in order; none for a broadcast
        READ or WRITE (the e-manual's Packet ID note)."""
        for ident in ids:
            servo = self.servos.get(ident)
            if servo is None or (ident == BROADCAST and not broadcast):
                continue
            params = b""
            if ping:
                params = servo.table[MODEL_NUMBER : MODEL_NUMBER + 2] + bytes(
                    [servo.table[FIRMWARE_VERSION]]
                )
            elif read is not None:
                error, params = servo.read(*read)
            raw = packet(ident, STATUS, bytes(params), error or 0)
            os.write(self._master, raw)
            self.packets.append(
                Packet(time.monotonic(), raw, "servo", ident, STATUS, bytes(params), error or 0)
            )


def _take_packet(buffer: bytearray) -> bytes | None:
    """The first whole packet in `buffer`, removed from it (bytes before a header dropped)."""
    start = buffer.find(HEADER)
    if start < 0:
        del buffer[: max(0, len(buffer) - 3)]
        return None
    del buffer[:start]
    if len(buffer) < 7:
        return None
    total = 7 + int.from_bytes(buffer[5:7], "little")
    if len(buffer) < total:
        return None
    raw = bytes(buffer[:total])
    del buffer[:total]
    return raw


def _words(params: bytes, count: int) -> list[int]:
    return [int.from_bytes(params[2 * i : 2 * i + 2], "little") for i in range(count)]


__all__ = ["NO_LOAD_SPEED", "DynamixelBus", "Packet", "Servo", "crc16", "packet"]
