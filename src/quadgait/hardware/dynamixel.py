"""How are Dynamixel X-series bus servos driven? `DynamixelServos`, over Protocol 2.0.

Twelve X-series servos (XL430, XM430, XH430) on one RS-485 or TTL bus, through ROBOTIS's own
client library, `dynamixel_sdk` (`pip install 'quadgait[dynamixel]'`; imported only by `open`).
Each motion frame is two bus transactions, whatever the number of joints: one Sync Write of the
twelve Goal Positions, and one Sync Read of the block Present Current, Present Velocity,
Present Position (addresses 126..135) that answers `positions` and `torques`.

A joint's angle (rad, the robot file's axes) and its servo's position (ticks, 4096 a turn) are
related by the joint's calibration, one line per joint in a YAML file (`load_calibration`,
docs/examples/dynamixel-servos.yaml):

    ticks = zero + direction · angle · 4096 / 2π   (rounded)
    angle = direction · (ticks − zero) · 2π / 4096

`zero` is what the servo reads with the joint at the robot file's zero, `direction` −1 where
the servo turns against the file's axis. The file also names the serial device, the baud rate
and the protocol.

Safety on the servos' side (`arm_watchdog`): the X-series' Bus Watchdog (98). It does not make
the servos limp. Per the e-manual, a servo whose torque is on and that hears no instruction
packet for the watchdog's time *stops*: it stays where it is, holding that position with
torque on, and refuses new goals (Data Range Error) until the watchdog is cleared. So a killed
control process leaves the robot frozen in its last pose rather than collapsing. Its overload
shutdown (Shutdown(63), on by default) still turns a servo's torque off if holding overloads
it. The Bus Watchdog is armed one 20 ms unit past `ServoBackend`'s watchdog, so that a stalled
loop in a living process is caught first by that one, which turns torque off; and after any
silence that long, `send` asks whether the Bus Watchdog fired (a process that hung and woke),
since the servos would then ignore every goal without a word, and goes limp if it did.

Sources (ROBOTIS e-manual, https://emanual.robotis.com/docs/en/dxl/x/ : the XL430-W250,
XM430-W350, XH430-W350 and XH430-V350 pages, "Control Table"; the Bus Watchdog(98), Operating
Mode(11), Profile Velocity(112), Goal Position(116), Torque Enable(64) and Shutdown(63)
sections; Protocol 2.0, https://emanual.robotis.com/docs/en/dxl/protocol2/).
"""

from __future__ import annotations

import logging
import math
import os
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, field_validator

from quadgait.files import (
    DataFileError,
    describe_validation_error,
    dump_yaml,
    read_yaml,
    write_atomically,
)
from quadgait.hardware.servos import HardwareError, Servos
from quadgait.robots import Robot

log = logging.getLogger(__name__)

# The X-series control table (the same addresses on every model this module knows; e-manual,
# each model's "Control Table of EEPROM Area" and "... RAM Area").
RETURN_DELAY_TIME = 9  # 1 byte, EEPROM, 2 µs units: how long a servo waits before it answers
OPERATING_MODE = 11  # 1 byte, EEPROM (writable with torque off only)
TORQUE_ENABLE = 64  # 1 byte: 0 off (free-run, no torque), 1 on (EEPROM locked)
BUS_WATCHDOG = 98  # 1 byte: 0 off (and clears its error), 1..127 armed (20 ms units), -1 fired
PROFILE_ACCELERATION = 108  # 4 bytes
PROFILE_VELOCITY = 112  # 4 bytes; 0: no profile, the servo goes straight to each goal
GOAL_POSITION = 116  # 4 bytes, ticks
PRESENT_CURRENT = 126  # 2 bytes, signed (the XL430's Present Load, 0.1 % units, sits here)
PRESENT_VELOCITY = 128  # 4 bytes, signed, 0.229 rev/min
PRESENT_POSITION = 132  # 4 bytes, signed, ticks
FEEDBACK = (PRESENT_CURRENT, PRESENT_POSITION + 4 - PRESENT_CURRENT)
"""The block one Sync Read takes each frame: (start address, length) = (126, 10)."""

POSITION_CONTROL = 3
"""Operating Mode(11) 3: position control within one turn, 0..4095 (the factory default)."""
TICKS = 4096
"""Ticks a turn (Goal Position(116): 0.088°/value, one turn 0..4095; 2048 is the centre)."""
WATCHDOG_UNIT = 0.020
WATCHDOG_LOOK = 0.25
"""s between looks at the servos' Bus Watchdog while frames flow: a watchdog that fired in a
living process (frames delayed on a loaded machine; bench_hardware saw it with the loop at
real-time priority) leaves the servos holding and ignoring goals, which no reply would say."""
"""s per unit of Bus Watchdog(98) (its section: "Unit: 20 [msec]"; the XH430-V350 page's
table says 20 μs, a slip its own Bus Watchdog section contradicts)."""
WATCHDOG_LARGEST = 127
BAUD_RATES = (9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000)
"""bps: the X-series' Baud Rate(8) table (0..7), less its 4.5 Mbps, which dynamixel_sdk's
PortHandler refuses (its getCFlagBaud lists no 4,500,000)."""
PROTOCOL = 2.0
MODELS: dict[int, tuple[str, float | None]] = {
    1060: ("XL430-W250", None),  # .../dxl/x/xl430-w250/: Present Load(126), 0.1 %, no current
    1020: ("XM430-W350", 2.69e-3),  # .../dxl/x/xm430-w350/: current "about 2.69 [mA]"
    1000: ("XH430-W350", 2.69e-3),  # .../dxl/x/xh430-w350/: Present Current(126) 2.69 [mA]
    1040: ("XH430-V350", 1.34e-3),  # .../dxl/x/xh430-v350/: Present Current(126) 1.34 [mA]
}
"""Model Number(0) -> (name, A per unit of Present Current(126), or None where the servo
reports load instead), from each model's e-manual page. Other models are refused until their
control table has been checked and they are added here."""

_TORQUE_PER_AMP_LARGEST = 100.0  # N·m/A at the joint: beyond any servo with a gearbox


class Joint(BaseModel):
    """One joint's servo: its bus id, its turning direction against the robot file's axis, what
    it reads at the file's zero (ticks) and, optionally, N·m at the joint per A of current."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    id: int = Field(ge=0, le=252, description="bus id (Protocol 2.0: 0..252)")
    direction: Literal[1, -1] = Field(description="+1, or -1 where the servo turns against")
    zero: int = Field(ge=0, le=TICKS - 1, description="ticks at the joint's zero angle")
    torque_per_amp: float | None = Field(
        None, gt=0, le=_TORQUE_PER_AMP_LARGEST, allow_inf_nan=False, description="N·m/A"
    )


class Calibration(BaseModel):
    """A robot's twelve Dynamixel servos: the bus (device, baud, protocol) and each joint's
    servo, keyed by the robot's joint names (in its joint order once loaded)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: str | None = Field(None, description="the robot file this calibration is for")
    device: str = Field(min_length=1, description="serial device, e.g. /dev/ttyUSB0")
    baud: int = Field(description="bps, one of the X-series' rates")
    protocol: float = Field(PROTOCOL, description="Dynamixel protocol: 2.0 only")
    joints: dict[str, Joint]

    @field_validator("baud")
    @classmethod
    def _a_rate_the_servos_and_the_sdk_have(cls, value: int) -> int:
        if value not in BAUD_RATES:
            allowed = ", ".join(f"{rate:,}" for rate in BAUD_RATES)
            raise ValueError(f"{value:,} bps is not an X-series rate; allowed: {allowed}")
        return value

    @field_validator("protocol")
    @classmethod
    def _protocol_two(cls, value: float) -> float:
        if value != PROTOCOL:
            raise ValueError(f"only Protocol 2.0 is supported (the X-series default), got {value}")
        return value


def to_ticks(angles: np.ndarray, zero: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Servo positions (ticks, int) of joint angles (rad): zero + direction · angle · 4096/2π."""
    return np.rint(zero + direction * np.asarray(angles) * (TICKS / (2 * np.pi))).astype(np.int64)


def to_angles(ticks: np.ndarray, zero: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Joint angles (rad) of servo positions (ticks): direction · (ticks − zero) · 2π/4096."""
    return direction * (np.asarray(ticks, dtype=float) - zero) * (2 * np.pi / TICKS)


def parse(data: object, robot: Robot) -> Calibration:
    """The one validation of a calibration for `robot`: raises `HardwareError` naming the first
    offending field (`joints.fl_knee.zero`) and what it allows."""
    if not isinstance(data, dict):
        raise HardwareError(
            f"a calibration is a mapping of fields, got {type(data).__name__}", "calibration"
        )
    try:
        calibration = Calibration.model_validate(data)
    except pydantic.ValidationError as error:
        location = error.errors()[0]["loc"]
        field = ".".join(str(part) for part in location) if location else "calibration"
        raise HardwareError(
            "invalid Dynamixel calibration:\n" + describe_validation_error(error, "  "), field
        ) from None
    return _for_robot(calibration, robot)


def _for_robot(calibration: Calibration, robot: Robot) -> Calibration:
    """`calibration` with its joints in `robot`'s order, after what needs the robot: every
    joint named once, ids unique, each joint's whole range within the servo's one turn."""
    if calibration.robot is not None and calibration.robot != robot.name:
        raise HardwareError(
            f"this calibration is for the {calibration.robot}, not the {robot.name}", "robot"
        )
    names = robot.joint_names
    for name in calibration.joints:
        if name not in names:
            raise HardwareError(
                f"joints.{name}: no such joint on the {robot.name}; its joints: "
                + ", ".join(names),
                f"joints.{name}",
            )
    for name in names:
        if name not in calibration.joints:
            raise HardwareError(
                f"joints.{name}: missing; a calibration names all twelve joints", f"joints.{name}"
            )
    owners: dict[int, str] = {}
    for name in names:
        joint = calibration.joints[name]
        if joint.id in owners:
            raise HardwareError(
                f"joints.{name}.id: id {joint.id} is already {owners[joint.id]}'s; each servo "
                "on the bus has its own id",
                f"joints.{name}.id",
            )
        owners[joint.id] = name
    given = [name for name in names if calibration.joints[name].torque_per_amp is not None]
    if given and len(given) < len(names):
        lacking = next(name for name in names if name not in given)
        raise HardwareError(
            f"joints.{lacking}.torque_per_amp: missing; give torque_per_amp for all twelve "
            "joints or for none (then no torques are reported)",
            f"joints.{lacking}.torque_per_amp",
        )
    lower, upper = robot.joint_array("lower").ravel(), robot.joint_array("upper").ravel()
    for index, name in enumerate(names):
        _check_reach(name, calibration.joints[name], lower[index], upper[index])
    return calibration.model_copy(
        update={"joints": {name: calibration.joints[name] for name in names}}
    )


def _check_reach(name: str, joint: Joint, lower: float, upper: float) -> None:
    """The joint's whole range must map into the servo's 0..4095 (position control mode's
    one turn), or the servo could not follow the joint across it."""
    ends = to_ticks(np.array([lower, upper]), joint.zero, joint.direction)
    if ends.min() >= 0 and ends.max() <= TICKS - 1:
        return
    span = to_ticks(np.array([lower, upper]), 0, joint.direction)
    low, high = -int(span.min()), TICKS - 1 - int(span.max())
    allowed = f"zero {low}..{high}" if low <= high else "no zero (the range exceeds one turn)"
    raise HardwareError(
        f"joints.{name}.zero: with zero {joint.zero} and direction {joint.direction:+d} the "
        f"joint's range {math.degrees(lower):.1f}..{math.degrees(upper):.1f}° needs ticks "
        f"{ends.min()}..{ends.max()}, outside the servo's 0..{TICKS - 1}; direction "
        f"{joint.direction:+d} allows {allowed}",
        f"joints.{name}.zero",
    )


def load_calibration(path: str | os.PathLike[str], robot: Robot) -> Calibration:
    """Read and check a calibration file for `robot`, before anything is opened."""
    try:
        data = read_yaml(path)
    except DataFileError as error:
        raise HardwareError(str(error), "file") from None
    try:
        return parse(data, robot)
    except HardwareError as error:
        raise HardwareError(f"{path}: {error}", error.field) from None


def save_calibration(calibration: Calibration, path: str | os.PathLike[str]) -> Path:
    """Write a calibration file atomically (a temporary file, then rename)."""
    header = (
        "quadgait Dynamixel servo calibration (docs/hardware.md)\n"
        "ticks = zero + direction · angle · 4096 / 2π; torque = direction · current · "
        "torque_per_amp"
    )
    data = calibration.model_dump(mode="json", exclude_none=True)
    data["joints"] = {
        name: {key: value for key, value in joint.items() if value is not None}
        for name, joint in data["joints"].items()
    }
    write_atomically(path, dump_yaml(data, header))
    return Path(path)


def _sdk():
    try:
        import dynamixel_sdk
    except ImportError:
        raise HardwareError(
            "the Dynamixel backend needs dynamixel-sdk: pip install 'quadgait[dynamixel]'",
            "backend",
        ) from None
    return dynamixel_sdk


def _four_bytes(value: int) -> list[int]:
    return [(int(value) >> shift) & 0xFF for shift in (0, 8, 16, 24)]


def _signed(value: int, bits: int) -> int:
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


class DynamixelServos(Servos):
    """Twelve X-series servos on one bus, as `ServoBackend` drives them (this module's
    docstring). `device` and `baud` override the calibration file's."""

    feedback = True
    realtime = False  # the SDK waits for each reply by polling the port without sleeping

    def __init__(
        self, calibration: Calibration, device: str | None = None, baud: int | None = None
    ) -> None:
        if baud is not None and baud not in BAUD_RATES:
            raise HardwareError(f"baud {baud} is not one of {BAUD_RATES}", "baud")
        self.calibration = calibration
        self.device = device or calibration.device
        self.baud = baud or calibration.baud
        self.names = tuple(calibration.joints)
        self.ids = [joint.id for joint in calibration.joints.values()]
        self.models: dict[str, str] = {}  # joint -> model name, from the pings
        self.read_failures = 0  # sync reads that did not come back whole
        self._port: Any = None
        self._packets: Any = None
        self._goals: Any = None
        self._feedback: Any = None
        self._torque_on = False
        self._watchdog: float | None = None  # s, the servos' Bus Watchdog once armed
        self._heard = 0.0  # time.monotonic() at the end of the last transaction
        self._looked = 0.0  # when the Bus Watchdog was last read
        self._current: np.ndarray | None = None  # the last read's Present Current, raw
        self._amps_per_unit: np.ndarray | None = None
        self._set_arrays()

    def _set_arrays(self) -> None:
        joints = list(self.calibration.joints.values())
        self._zero = np.array([joint.zero for joint in joints], dtype=float)
        self._direction = np.array([joint.direction for joint in joints], dtype=float)
        per_amp = [joint.torque_per_amp for joint in joints]
        self._torque_per_amp = None if None in per_amp else np.array(per_amp, dtype=float)

    # -- Servos ----------------------------------------------------------------------------

    def open(self) -> None:
        """Open the port, find all twelve servos, and set them up for position control with
        torque off; the first `send` turns torque on after writing its goals (no jump)."""
        sdk = _sdk()
        port = sdk.PortHandler(self.device)
        try:
            opened = port.openPort() and port.setBaudRate(self.baud)
        except OSError as error:  # pyserial's SerialException is one
            raise HardwareError(f"cannot open {self.device}: {error}", "device") from None
        if not opened:
            raise HardwareError(f"cannot open {self.device} at {self.baud} bps", "device")
        self._port, self._packets = port, sdk.PacketHandler(PROTOCOL)
        try:
            self._find_servos()
            for name, servo in zip(self.names, self.ids, strict=True):
                self._write(name, servo, TORQUE_ENABLE, 1, 0)
                mode = self._read(name, servo, OPERATING_MODE, 1)
                if mode != POSITION_CONTROL:  # EEPROM: written only when it differs
                    self._write(name, servo, OPERATING_MODE, 1, POSITION_CONTROL)
                # 0 clears a Bus Watchdog error left by a process that died, so that goals
                # are accepted again; arm_watchdog arms it.
                self._write(name, servo, BUS_WATCHDOG, 1, 0)
                # No profile: the engine already keeps each joint within its speed limit.
                self._write(name, servo, PROFILE_VELOCITY, 4, 0)
                self._write(name, servo, PROFILE_ACCELERATION, 4, 0)
                delay = self._read(name, servo, RETURN_DELAY_TIME, 1)
                if delay:
                    log.warning(
                        "%s (id %d) waits %d µs before each answer (Return Delay Time(9) = %d): "
                        "%.1f ms a frame for twelve; set it to 0 with Dynamixel Wizard",
                        name,
                        servo,
                        2 * delay,
                        delay,
                        12 * 2 * delay / 1000,
                    )
        except BaseException:
            self._release()
            raise
        self._torque_on = False
        self._goals = sdk.GroupSyncWrite(port, self._packets, GOAL_POSITION, 4)
        self._feedback = sdk.GroupSyncRead(port, self._packets, *FEEDBACK)
        for servo in self.ids:
            self._goals.addParam(servo, [0, 0, 0, 0])
            self._feedback.addParam(servo)

    def arm_watchdog(self, timeout: float) -> str:
        """Arm each servo's Bus Watchdog one unit (20 ms) past `timeout`: in a living process
        `ServoBackend`'s own watchdog turns torque off first; the servos' acts when the process
        died or hangs (this module's docstring says what it does)."""
        units = min(WATCHDOG_LARGEST, max(1, math.ceil(timeout / WATCHDOG_UNIT - 1e-9) + 1))
        for name, servo in zip(self.names, self.ids, strict=True):
            self._write(name, servo, BUS_WATCHDOG, 1, units)
        self._watchdog = units * WATCHDOG_UNIT
        return (
            f"each servo's Bus Watchdog (98) at {units} × 20 ms = {units * 20} ms: a servo with "
            "torque on that hears no packet for that long stops and holds its position with "
            "torque on (the X-series cannot go limp on a silent bus) and refuses new goals "
            "until the next start clears it; its overload shutdown (Shutdown(63), on by "
            "default) still turns its torque off if holding overloads it"
        )

    def send(self, angles: np.ndarray) -> None:
        angles = np.asarray(angles, dtype=float).reshape(12)
        if not np.all(np.isfinite(angles)):
            bad = ", ".join(
                n for n, a in zip(self.names, angles, strict=True) if not np.isfinite(a)
            )
            raise HardwareError(f"non-finite target for {bad}; nothing was sent", "angles")
        if self._torque_on and self._watchdog is not None:
            self._check_watchdogs()
        ticks = np.clip(to_ticks(angles, self._zero, self._direction), 0, TICKS - 1)
        for servo, goal in zip(self.ids, ticks, strict=True):
            self._goals.changeParam(servo, _four_bytes(goal))
        try:
            result = self._goals.txPacket()
        except OSError as error:
            raise HardwareError(f"the goal positions did not go out: {error}", "bus") from None
        self._check(result, "the goal positions did not go out")
        self._heard = time.monotonic()
        if not self._torque_on:  # the first send: goals first, then torque, so nothing jumps
            self._torque(1)
            unconfirmed = self._torque_left(1)
            if unconfirmed:
                self.limp()
                raise HardwareError(
                    "torque did not come on for " + ", ".join(unconfirmed) + "; all went limp",
                    "joints",
                )
            self._torque_on = True

    def positions(self) -> np.ndarray | None:
        """The measured angles (12,), rad, from this frame's one Sync Read (which also takes
        the currents `torques` reports); None when it did not come back whole."""
        read = self._feedback
        if read is None:
            return None
        self._current = None
        try:
            result = read.txRxPacket()
        except OSError as error:
            result, detail = None, str(error)
        else:
            detail = self._packets.getTxRxResult(result)
            self._heard = time.monotonic()
        if result != 0:
            self.read_failures += 1
            if self.read_failures == 1 or self.read_failures % 1000 == 0:
                log.warning("servo read failed (%d so far): %s", self.read_failures, detail)
            return None
        ticks = [_signed(read.getData(s, PRESENT_POSITION, 4), 32) for s in self.ids]
        current = [_signed(read.getData(s, PRESENT_CURRENT, 2), 16) for s in self.ids]
        self._current = np.array(current, dtype=float)
        return to_angles(np.array(ticks), self._zero, self._direction)

    def torques(self) -> np.ndarray | None:
        """N·m at each joint, from the last read's Present Current and the file's
        torque_per_amp (a linear motor model); None without them."""
        if self._torque_per_amp is None or self._current is None or self._amps_per_unit is None:
            return None
        return self._direction * self._current * self._amps_per_unit * self._torque_per_amp

    def limp(self) -> None:
        """Torque off on all twelve (one Sync Write, confirmed by one Sync Read, sent again
        where a servo did not confirm). Never raises: it is the last thing a fault does."""
        if self._port is None:
            return
        self._torque_on = False
        for attempt in range(2):
            self._port.is_using = False  # a transaction an exception cut short left it set
            try:
                self._torque(0)
                unconfirmed = self._torque_left(0)
            except (OSError, HardwareError) as error:
                unconfirmed = [f"all ({error})"]
            if not unconfirmed:
                return
            log.error(
                "torque off not confirmed by %s%s",
                ", ".join(unconfirmed),
                "; sent again" if attempt == 0 else "",
            )

    def close(self) -> None:
        """Disarm the Bus Watchdog (so a servo later turned on by hand is not stopped by it)
        and release the port."""
        if self._port is None:
            return
        try:
            self._sync_write(BUS_WATCHDOG, 1, 0)
            # A Sync Write has no answer: read the watchdogs back, which also makes sure the
            # write has left the port before it is closed.
            group = _sdk().GroupSyncRead(self._port, self._packets, BUS_WATCHDOG, 1)
            for servo in self.ids:
                group.addParam(servo)
            result = group.txRxPacket()
            armed = [
                name
                for name, servo in zip(self.names, self.ids, strict=True)
                if result != 0 or group.getData(servo, BUS_WATCHDOG, 1) != 0
            ]
            if armed:
                log.warning("bus watchdogs not confirmed disarmed: %s", ", ".join(armed))
        except (OSError, HardwareError) as error:
            log.warning("could not disarm the bus watchdogs: %s", error)
        self._release()

    # -- calibration by hand (quadgait.hardware.servo_guide) -------------------------------

    def shift_zero(self, index: int, radians: float) -> None:
        """Move joint `index` by `radians` (its zero moves; the commanded angle stays)."""
        joint = list(self.calibration.joints.values())[index]
        zero = joint.zero + joint.direction * round(radians * TICKS / (2 * np.pi))
        self._replace(index, zero=zero)

    def flip_direction(self, index: int, angle: float) -> None:
        """Reverse joint `index`'s direction, keeping its servo where it is at `angle` (rad)."""
        joint = list(self.calibration.joints.values())[index]
        zero = joint.zero + round(2 * joint.direction * angle * TICKS / (2 * np.pi))
        self._replace(index, direction=-joint.direction, zero=zero)

    def save_calibration(self, path: str | os.PathLike[str]) -> Path:
        return save_calibration(self.calibration, path)

    def calibration_state(self) -> object:
        return self.calibration  # (immutable: each change makes a new one)

    def restore_calibration(self, state: object) -> None:
        if not isinstance(state, Calibration):
            raise TypeError(f"not a calibration_state(): {type(state).__name__}")
        self.calibration = state

    def _replace(self, index: int, **changes: int) -> None:
        name = self.names[index]
        joint = self.calibration.joints[name]
        try:
            changed = Joint.model_validate({**joint.model_dump(), **changes})
        except pydantic.ValidationError as error:
            raise HardwareError(
                f"joints.{name}: " + describe_validation_error(error), f"joints.{name}.zero"
            ) from None
        self.calibration = self.calibration.model_copy(
            update={"joints": {**self.calibration.joints, name: changed}}
        )
        self._set_arrays()

    # -- the bus ---------------------------------------------------------------------------

    def _check_watchdogs(self) -> None:
        """After a silence as long as the servos' Bus Watchdog (a process that hung), and every
        `WATCHDOG_LOOK` s anyway, ask whether it fired: then they hold their pose and ignore
        every goal sent (a Sync Write has no answer to say so), so they go limp and the fault
        is raised."""
        now = time.monotonic()
        quiet = now - self._heard
        hung = quiet > self._watchdog - WATCHDOG_UNIT
        if not hung and now - self._looked < WATCHDOG_LOOK:
            return
        self._looked = now
        group = _sdk().GroupSyncRead(self._port, self._packets, BUS_WATCHDOG, 1)
        for servo in self.ids:
            group.addParam(servo)
        result = group.txRxPacket()
        self._heard = time.monotonic()
        if result != 0:
            self.limp()
            asked = (
                f"after {quiet * 1000:.0f} ms of silence on the bus"
                if hung
                else f"at the look every {WATCHDOG_LOOK * 1000:.0f} ms"
            )
            raise HardwareError(
                f"asked whether their bus watchdog fired ({asked}), the servos did not answer "
                f"({self._packets.getTxRxResult(result)}); all went limp",
                "bus",
            )
        fired = [
            name
            for name, servo in zip(self.names, self.ids, strict=True)
            if group.getData(servo, BUS_WATCHDOG, 1) == 0xFF  # -1: it fired
        ]
        if fired:
            self.limp()
            raise HardwareError(
                f"the bus watchdog of {', '.join(fired)} fired (no packet for "
                f"{self._watchdog * 1000:.0f} ms: the process hung): they held their pose and "
                "ignored new goals; all went limp. Start the robot again.",
                "bus",
            )

    def _find_servos(self) -> None:
        """Ping all twelve; each must answer as a model this module knows."""
        units = []
        for name, servo in zip(self.names, self.ids, strict=True):
            model, result, _ = self._packets.ping(self._port, servo)
            if result != 0:
                raise HardwareError(
                    f"joints.{name}.id: servo {servo} ({name}) does not answer on "
                    f"{self.device} at {self.baud} bps: {self._packets.getTxRxResult(result)} "
                    "(check its id, baud rate, power and cable)",
                    f"joints.{name}.id",
                )
            if model not in MODELS:
                known = ", ".join(f"{label} ({number})" for number, (label, _) in MODELS.items())
                raise HardwareError(
                    f"joints.{name}.id: servo {servo} ({name}) is model {model}, whose control "
                    f"table this module has not been checked against; it knows {known}",
                    f"joints.{name}.id",
                )
            label, amps = MODELS[model]
            if amps is None and self._torque_per_amp is not None:
                raise HardwareError(
                    f"joints.{name}.torque_per_amp: servo {servo} is an {label}, which reports "
                    "load, not current; drop torque_per_amp from the file",
                    f"joints.{name}.torque_per_amp",
                )
            self.models[name] = label
            units.append(amps if amps is not None else 0.0)
        self._amps_per_unit = np.array(units)

    def _write(self, name: str, servo: int, address: int, size: int, value: int) -> None:
        write = {1: self._packets.write1ByteTxRx, 4: self._packets.write4ByteTxRx}[size]
        result, error = write(self._port, servo, address, value)
        self._heard = time.monotonic()
        self._check(result, f"{name} (id {servo}) did not take {value} at address {address}", error)

    def _read(self, name: str, servo: int, address: int, size: int) -> int:
        read = {1: self._packets.read1ByteTxRx, 4: self._packets.read4ByteTxRx}[size]
        value, result, error = read(self._port, servo, address)
        self._heard = time.monotonic()
        self._check(result, f"{name} (id {servo}) did not answer a read of {address}", error)
        return value

    def _check(self, result: int, what: str, error: int = 0) -> None:
        if result != 0:
            raise HardwareError(f"{what}: {self._packets.getTxRxResult(result)}", "bus")
        if error & 0x7F:
            raise HardwareError(f"{what}: {self._packets.getRxPacketError(error)}", "bus")

    def _sync_write(self, address: int, size: int, value: int) -> None:
        sdk = _sdk()
        group = sdk.GroupSyncWrite(self._port, self._packets, address, size)
        for servo in self.ids:
            group.addParam(servo, _four_bytes(value)[:size])
        self._check(group.txPacket(), f"the sync write of {value} at address {address} failed")

    def _torque(self, on: int) -> None:
        self._sync_write(TORQUE_ENABLE, 1, on)

    def _torque_left(self, on: int) -> list[str]:
        """The joints whose Torque Enable does not read `on` (all of them if the read fails)."""
        group = _sdk().GroupSyncRead(self._port, self._packets, TORQUE_ENABLE, 1)
        for servo in self.ids:
            group.addParam(servo)
        result = group.txRxPacket()
        self._heard = time.monotonic()
        if result != 0:
            return list(self.names)
        return [
            name
            for name, servo in zip(self.names, self.ids, strict=True)
            if group.getData(servo, TORQUE_ENABLE, 1) != on
        ]

    def _release(self) -> None:
        try:
            self._port.closePort()
        except OSError as error:
            log.warning("closing %s: %s", self.device, error)
        self._port = self._goals = self._feedback = self._watchdog = None
