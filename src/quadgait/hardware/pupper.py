"""How does quadgait drive a Stanford Pupper's twelve hobby servos? PWM pins through pigpiod.

The Pupper (Stanford Student Robotics' StanfordQuadruped, `pupper/HardwareInterface.py`) drives
each servo from one of a Raspberry Pi's GPIO pins with pigpio's software PWM: 250 Hz pulses,
a duty-cycle range of 4000 (so one duty step is one microsecond of pulse), 1500 µs at a
servo's neutral. `PupperServos` does the same through the `pigpio` client library and the
pigpiod daemon (`pip install 'quadgait[pupper]'`; on the Pi, `sudo pigpiod`):

* **Calibration file** (YAML, `load_calibration`): per joint of the robot file, its `pin`
  (BCM GPIO), `neutral` (rad: the servo's angle at `neutral_us`), `direction` (+1, or −1 for a
  servo mounted against the robot file's axis), `us_per_rad` and the servo's own pulse limits;
  for the file, the PWM frequency and range, the neutral pulse and `knee_linkage`.
  docs/examples/pupper-servos.yaml is StanfordQuadruped's default calibration.
* **Angle to pulse** (`pulse_widths`, `duty_cycles`): pulse = neutral_us + direction ·
  us_per_rad · (servo angle − neutral), clipped to the servo's limits, and the duty cycle
  int(pulse / 1e6 · frequency · range), as `pwm_to_duty_cycle` computes it: a calibration
  made for StanfordQuadruped gives the same bytes on the wire.
* **The knee linkage.** The Pupper's knee servo sits at the hip and turns the lower leg through
  a linkage, so it sets the lower leg's angle from the leg's vertical (StanfordQuadruped's
  knee angle, `hip_angle − (π − β)` in `pupper/Kinematics.py`), not the angle between the two
  links. On quadgait's abductor-hip-knee chain (`quadgait.kinematics`: hip and knee both turn
  about the leg frame's y, the lower leg at hip + knee from the downward vertical, positive
  backward, as StanfordQuadruped measures both) that servo's angle is hip + knee. With
  `knee_linkage: true` each knee's `neutral` is that angle (−45° on the Pupper).
* **Round trips.** pigpio's socket client makes one round trip per call: a frame is one
  `update_script` (the watchdog's heartbeat) and twelve `set_PWM_dutycycle`, thirteen in all,
  each a 16-byte command and a 16-byte reply.
* **The hardware watchdog** (`watchdog_script`): a script stored in pigpiod watches a
  heartbeat, its parameter p0, which each frame bumps first (the one `update_script`); when it
  has not changed for the timeout, the script turns every servo pin's pulses off and ends. A
  killed control process or a broken link leaves the servos limp within the timeout and two
  of the script's looks (`arm_watchdog` says how long). Once it has ended nothing watches the
  pins, so a process that comes back from a silence that long (it knows how long it was
  quiet) refuses to `send`: the servos stay off until the robot is started again.

Leg order: StanfordQuadruped's arrays are [abduction, hip, knee] × [FR, FL, BR, BL];
quadgait's are legs fl, fr, rl, rr, and its abduction is positive outward on both sides (the
right legs' frames are mirrored), where StanfordQuadruped's turns about the body's x: a right
leg's abduction `direction` is StanfordQuadruped's servo multiplier times −1.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import struct
import time
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pydantic
from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from quadgait.files import (
    DataFileError,
    describe_validation_error,
    dump_yaml,
    read_yaml,
    write_atomically,
)
from quadgait.hardware.servos import HardwareError, Servos
from quadgait.robots import Robot
from quadgait.robots.description import Chain

log = logging.getLogger(__name__)

PWM_FREQUENCY = 250
"""Hz, StanfordQuadruped's `PWMParams.freq`: one pigpio PWM frequency at its 5 µs sampling."""
PWM_RANGE = 4000
"""StanfordQuadruped's `PWMParams.range`: with 250 Hz, one duty step per µs of pulse."""
NEUTRAL_US = 1500.0
"""µs, StanfordQuadruped's `ServoParams.neutral_position_pwm`: the middle of a servo's travel."""
PINS = (0, 27)
"""BCM GPIO numbers on a Raspberry Pi's 40-pin header."""
PULSES = (500.0, 2500.0)
"""µs: the widest pulses hobby servos take (most use 1000–2000, many 500–2500)."""
US_PER_RAD = (200.0, 2000.0)
"""µs/rad: from a 270° servo over 1000 µs (212) to a 90° one over 2000 µs (1273), and room."""
FREQUENCIES = (40, 400)
"""Hz: analog servos take 50 Hz; digital ones up to about 333 Hz."""
RANGES = (25, 40000)
"""pigpio's duty-cycle ranges (`set_PWM_range`)."""
NEUTRAL = math.pi
"""rad: the largest |neutral| a joint may have."""
WATCHDOG_TIMEOUTS = (0.005, 10.0)
"""s: the hardware watchdog's timeouts `arm_watchdog` takes."""
INITING_WAIT = 2.0
"""s to wait for pigpiod to make a stored script ready to run."""


def _within(low: float, high: float, unit: str) -> AfterValidator:
    def check(value: float) -> float:
        if not (math.isfinite(value) and low <= value <= high):
            kind = "" if isinstance(value, int) else " a finite number"
            raise ValueError(f"must be{kind} within {low:g}..{high:g} {unit}".rstrip())
        return value

    return AfterValidator(check)


StrictInt = Annotated[int, Field(strict=True)]


class JointServo(BaseModel):
    """One joint's servo: where it is wired and how its pulse follows the angle."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    pin: Annotated[StrictInt, _within(*PINS, "(a BCM GPIO number)")]
    neutral: Annotated[float, _within(-NEUTRAL, NEUTRAL, "rad")] = Field(
        description="the servo's angle at neutral_us, rad (a linkage knee: hip + knee)"
    )
    direction: Literal[1, -1] = Field(description="-1 where the servo turns against the axis")
    us_per_rad: Annotated[float, _within(*US_PER_RAD, "µs/rad")]
    pulse_min_us: Annotated[float, _within(*PULSES, "µs")] = PULSES[0]
    pulse_max_us: Annotated[float, _within(*PULSES, "µs")] = PULSES[1]

    @pydantic.field_validator("pulse_max_us")
    @classmethod
    def _above_the_minimum(cls, value: float, info: pydantic.ValidationInfo) -> float:
        low = info.data.get("pulse_min_us")
        if low is not None and not value > low:
            raise ValueError(f"must be above pulse_min_us ({low:g} µs)")
        return value


class ServoCalibration(BaseModel):
    """A Pupper-style robot's twelve PWM servos (module docstring). `joints` are keyed by the
    robot file's joint names; `load_calibration` checks them against the robot and puts them in
    its joint order, which `PupperServos` relies on."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: str | None = Field(None, description="the robot file's name, where the file says")
    pwm_frequency: Annotated[StrictInt, _within(*FREQUENCIES, "Hz")] = PWM_FREQUENCY
    pwm_range: Annotated[StrictInt, _within(*RANGES, "")] = PWM_RANGE
    neutral_us: Annotated[float, _within(*PULSES, "µs")] = NEUTRAL_US
    knee_linkage: bool = Field(description="the knee servo sets the lower leg's angle (Pupper)")
    joints: dict[str, JointServo]

    @cached_property
    def table(self) -> _Table:
        """The joints' figures as arrays in the file's (after loading: the robot's) order."""
        return _Table.of(self)

    def to_yaml(self, header: str = "") -> str:
        return dump_yaml(self.model_dump(exclude_none=True), header)


@dataclass(frozen=True)
class _Table:
    """A calibration's joints as arrays (12,), for the conversions in the control loop."""

    pins: list[int]
    neutral: np.ndarray
    direction: np.ndarray
    us_per_rad: np.ndarray
    low: np.ndarray  # pulse_min_us
    high: np.ndarray  # pulse_max_us

    @classmethod
    def of(cls, calibration: ServoCalibration) -> _Table:
        joints = calibration.joints.values()

        def column(field: str) -> np.ndarray:
            return np.array([getattr(joint, field) for joint in joints], dtype=float)

        return cls(
            [joint.pin for joint in joints],
            *(column(field) for field in ("neutral", "direction", "us_per_rad")),
            column("pulse_min_us"),
            column("pulse_max_us"),
        )


# -- the calibration file -----------------------------------------------------------------------


def parse_calibration(
    data: Any, robot: Robot, source: str = "servo calibration"
) -> ServoCalibration:
    """A calibration from plain data, checked against `robot`, its joints in the robot's order.
    Raises `HardwareError` naming each offending field (`joints.fl_knee.pin`) and its range."""
    if not isinstance(data, dict):
        raise HardwareError(f"{source}: expected a mapping of fields, got {type(data).__name__}")
    try:
        calibration = ServoCalibration.model_validate(data)
    except pydantic.ValidationError as error:
        first = ".".join(str(part) for part in error.errors()[0]["loc"])
        raise HardwareError(
            f"{source}: invalid servo calibration:\n" + describe_validation_error(error, "  "),
            field=first or None,
        ) from None
    problems = _problems(calibration, robot)
    if problems:
        raise HardwareError(
            f"{source}: invalid servo calibration for {robot.name}:\n"
            + "\n".join(f"  {field}: {message}" for field, message in problems),
            field=problems[0][0],
        )
    # Validated again in the robot's joint order (a fresh model: its `table` follows that order).
    ordered = {name: data["joints"][name] for name in robot.joint_names}
    return ServoCalibration.model_validate({**data, "joints": ordered})


def _problems(calibration: ServoCalibration, robot: Robot) -> list[tuple[str, str]]:
    """What the robot cannot use in a calibration that is valid on its own: (field, message)."""
    problems = []
    if calibration.robot is not None and calibration.robot != robot.name:
        problems.append(("robot", f"the file is for {calibration.robot}, not {robot.name}"))
    names = robot.joint_names
    for name in names:
        if name not in calibration.joints:
            problems.append(
                (f"joints.{name}", f"missing: {robot.name} has joints {', '.join(names)}")
            )
    for name in calibration.joints:
        if name not in names:
            problems.append((f"joints.{name}", f"not a joint of {robot.name} ({', '.join(names)})"))
    owner: dict[int, str] = {}
    for name, joint in calibration.joints.items():
        if joint.pin in owner:
            problems.append(
                (
                    f"joints.{name}.pin",
                    f"GPIO {joint.pin} is {owner[joint.pin]}'s too; one pin a joint",
                )
            )
        owner.setdefault(joint.pin, name)
    period = 1e6 / calibration.pwm_frequency
    for name, joint in calibration.joints.items():
        if joint.pulse_max_us >= period:
            problems.append(
                (
                    f"joints.{name}.pulse_max_us",
                    f"{joint.pulse_max_us:g} µs does not fit the {period:g} µs period of "
                    f"{calibration.pwm_frequency} Hz pulses",
                )
            )
    if calibration.knee_linkage and robot.chain is not Chain.ABDUCTOR_HIP_KNEE:
        problems.append(
            (
                "knee_linkage",
                f"a knee linkage needs the abductor-hip-knee chain; {robot.name} has {robot.chain}",
            )
        )
    return problems


def load_calibration(path: str | os.PathLike[str], robot: Robot) -> ServoCalibration:
    """Read and check a calibration file for `robot` (`parse_calibration`); raises
    `HardwareError` for a file that is missing, not YAML, or that the robot cannot use."""
    try:
        data = read_yaml(path)
    except DataFileError as error:
        raise HardwareError(str(error), field=None) from None
    return parse_calibration(data, robot, str(path))


def save_calibration(calibration: ServoCalibration, path: str | os.PathLike[str]) -> None:
    """Write a calibration file atomically (readers see the old file or the whole new one)."""
    write_atomically(path, calibration.to_yaml("quadgait servo calibration (hardware/pupper.py)"))


# -- angles to pulses ---------------------------------------------------------------------------


def servo_angles(calibration: ServoCalibration, angles: np.ndarray) -> np.ndarray:
    """The servos' angles (12,), rad, for joint angles (12,) in the robot's order: the joint
    angles, but a linkage knee's is hip + knee (module docstring)."""
    servo = np.array(angles, dtype=float).reshape(12)
    if calibration.knee_linkage:
        servo[2::3] += servo[1::3]
    return servo


def joint_angles(calibration: ServoCalibration, servo: np.ndarray) -> np.ndarray:
    """The inverse of `servo_angles`."""
    angles = np.array(servo, dtype=float).reshape(12)
    if calibration.knee_linkage:
        angles[2::3] -= angles[1::3]
    return angles


def pulse_widths(calibration: ServoCalibration, angles: np.ndarray) -> np.ndarray:
    """Pulse widths (12,), µs, for joint angles (12,), rad, clipped to each servo's limits
    (StanfordQuadruped's `angle_to_pwm`, with our direction and knee linkage)."""
    table = calibration.table
    servo = servo_angles(calibration, angles)
    pulses = calibration.neutral_us + table.direction * table.us_per_rad * (servo - table.neutral)
    return np.clip(pulses, table.low, table.high)


def duty_cycles(calibration: ServoCalibration, pulses: np.ndarray) -> list[int]:
    """The duty cycles `set_PWM_dutycycle` takes for pulse widths (12,), µs: StanfordQuadruped's
    `pwm_to_duty_cycle`, int(pulse / 1e6 · frequency · range), to the same bits."""
    cycles = (
        np.asarray(pulses, dtype=float) / 1e6 * calibration.pwm_frequency * calibration.pwm_range
    )
    return cycles.astype(int).tolist()


def pulses_of(calibration: ServoCalibration, cycles: np.ndarray) -> np.ndarray:
    """The pulse widths (µs) duty cycles give (within a duty step)."""
    return (
        np.asarray(cycles, dtype=float) * 1e6 / (calibration.pwm_frequency * calibration.pwm_range)
    )


def angles_of(calibration: ServoCalibration, pulses: np.ndarray) -> np.ndarray:
    """The joint angles (12,), rad, that pulse widths (12,), µs, stand for (unclipped ones)."""
    table = calibration.table
    servo = table.neutral + (np.asarray(pulses, dtype=float) - calibration.neutral_us) / (
        table.direction * table.us_per_rad
    )
    return joint_angles(calibration, servo)


# -- the hardware watchdog ----------------------------------------------------------------------


def watchdog_poll(timeout: float) -> int:
    """ms between the watchdog script's looks at the heartbeat: a twentieth of the timeout."""
    return int(min(20, max(1, round(timeout * 1000 / 20))))


def watchdog_script(pins: list[int], timeout: float, poll: int) -> str:
    """The pigpio script (abyz.me.uk/rpi/pigpio/pigs.html#Scripts) that turns `pins`' pulses
    off when its parameter p0, the heartbeat, has not changed for `timeout` s; it looks every
    `poll` ms. Before the first heartbeat (p0 = 0) it only waits: the pins are already off.
    In pigpio's script machine a command's result goes to the accumulator A and the flags F;
    `cmp x` sets F = A − x; `jz`, `jnz`, `jm` jump on F zero, non-zero, negative; `tick` is
    pigpiod's microsecond clock (wrapping at 2³², so only differences are used)."""
    return "\n".join(
        (
            f"tag 1 mils {poll} lda p0 cmp 0 jz 1",  # wait for the first heartbeat
            "tag 2 lda p0 sta v0 tick sta v1",  # a heartbeat: v0 = it, v1 = when (tick)
            f"tag 3 mils {poll} lda p0 cmp v0 jnz 2",  # a newer one came: start over
            f"tick sub v1 cmp {round(timeout * 1e6)} jm 3",  # not yet `timeout` since: look again
            " ".join(f"pwm {pin} 0" for pin in pins),  # else every pin off, and the script ends
        )
    )


# -- the servos ---------------------------------------------------------------------------------


def _pigpio():
    try:
        import pigpio
    except ImportError:
        raise HardwareError(
            "the Pupper backend needs the pigpio client library: pip install 'quadgait[pupper]'"
        ) from None
    return pigpio


class PupperServos(Servos):
    """Twelve hobby servos on a Raspberry Pi's GPIO pins, through pigpiod at `host`:`port`
    (module docstring). `calibration` comes from `load_calibration` (the robot's order)."""

    feedback = False

    def __init__(
        self, calibration: ServoCalibration, host: str = "localhost", port: int = 8888
    ) -> None:
        self.calibration = calibration
        self.host, self.port = host, int(port)
        self._pi = None
        self._errors: tuple[type[BaseException], ...] = (OSError,)
        self._script: int | None = None
        self._timeout = 0.0
        self._margin = 0.0
        self._heartbeat = 0
        self._fed_at: float | None = None  # when the last heartbeat went out (monotonic)
        self._tripped: str | None = None
        self._limp = True
        self._angles: np.ndarray | None = None  # the last angles sent
        self.clipped = 0  # frames in which a servo's pulse limits held a pulse

    @property
    def pins(self) -> list[int]:
        return self.calibration.table.pins

    # -- Servos -----------------------------------------------------------------------------

    def open(self) -> None:
        if self._pi is not None:
            self.close()
        pigpio = _pigpio()
        self._errors = (pigpio.error, OSError, struct.error)
        pi = pigpio.pi(self.host, self.port, show_errors=False)
        if not pi.connected:
            raise HardwareError(
                f"cannot reach pigpiod at {self.host}:{self.port}: start it on the Pi "
                "(sudo pigpiod), or name where it runs (--pigpio HOST:PORT)",
                field="pigpio",
            )
        self._pi = pi
        self._tripped, self._script, self._fed_at = None, None, None
        frequency, duty_range = self.calibration.pwm_frequency, self.calibration.pwm_range
        try:
            for pin in self.pins:
                got = pi.set_PWM_frequency(pin, frequency)
                if got != frequency:
                    raise HardwareError(
                        f"pigpiod gives GPIO {pin} {got} Hz pulses, not {frequency} Hz: its "
                        "sample rate (pigpiod -s) offers other frequencies; choose one of "
                        "them as pwm_frequency",
                        field="pwm_frequency",
                    )
                real = pi.set_PWM_range(pin, duty_range)
                pi.set_PWM_dutycycle(pin, 0)
        except self._errors as error:
            self._drop()
            raise HardwareError(f"pigpiod refused the PWM setup: {error}") from None
        except HardwareError:
            self._drop()
            raise
        self._limp = True
        log.info(
            "pigpiod %s:%d: %d pins at %d Hz, %.1f µs a step",
            self.host,
            self.port,
            len(self.pins),
            frequency,
            1e6 / frequency / real,
        )

    def arm_watchdog(self, timeout: float) -> str:
        pi = self._connected()
        low, high = WATCHDOG_TIMEOUTS
        if not low <= timeout <= high:
            raise HardwareError(f"the hardware watchdog takes {low:g}..{high:g} s, got {timeout!r}")
        self._forget_script()
        poll = watchdog_poll(timeout)
        pigpio = _pigpio()
        try:
            self._script = pi.store_script(watchdog_script(self.pins, timeout, poll).encode())
            deadline = time.monotonic() + INITING_WAIT
            # pigpiod readies a stored script in a thread of its own; until then it won't run.
            while pi.script_status(self._script)[0] == pigpio.PI_SCRIPT_INITING:
                if time.monotonic() > deadline:
                    raise HardwareError("pigpiod did not make the watchdog script ready")
                time.sleep(0.001)
            pi.run_script(self._script, [0])
        except (*self._errors, HardwareError) as error:
            self._forget_script()
            raise HardwareError(f"pigpiod refused the watchdog script: {error}") from None
        script, self._timeout, self._heartbeat = self._script, float(timeout), 0
        # A heartbeat that leaves later than this after the last one may find the script has
        # ended (module docstring): `send` then refuses to drive the pins. The margin covers
        # one round trip; the script's clock starts when it sees a heartbeat, never earlier.
        self._margin = max(0.002, timeout / 20)
        self._fed_at, self._tripped = None, None
        pins = ", ".join(str(pin) for pin in self.pins)
        return (
            f"pigpiod script {script} turns GPIO {pins} off when no frame has come for "
            f"{timeout * 1000:.0f} ms (it looks every {poll} ms), so a dead control process "
            f"leaves the servos limp within {timeout * 1000 + 2 * poll:.0f} ms"
        )

    def send(self, angles: np.ndarray) -> None:
        pi = self._connected()
        angles = np.asarray(angles, dtype=float).reshape(12)
        if not np.all(np.isfinite(angles)):
            raise HardwareError("a non-finite joint angle; nothing was sent")
        if self._script is None:
            raise HardwareError("arm the hardware watchdog before driving the servos")
        now = time.monotonic()
        if self._tripped is None and self._fed_at is not None:
            quiet = now - self._fed_at
            if quiet >= self._timeout - self._margin:
                self._tripped = (
                    f"no frame for {quiet * 1000:.0f} ms: pigpiod's watchdog script "
                    f"({self._timeout * 1000:.0f} ms) may have turned the servos off, so they "
                    "stay off; start the robot again"
                )
                self.limp()
        if self._tripped is not None:
            raise HardwareError(self._tripped)
        pulses = pulse_widths(self.calibration, angles)
        cycles = duty_cycles(self.calibration, pulses)
        table = self.calibration.table
        clipped = (pulses <= table.low) | (pulses >= table.high)
        if clipped.any():
            self._clipped(np.flatnonzero(clipped), pulses)
        self._heartbeat = self._heartbeat % 0x7FFFFFFF + 1  # 1..2³¹−1: never the script's 0
        try:
            # The heartbeat first: the script's clock restarts before any pin is driven.
            pi.update_script(self._script, [self._heartbeat])
            self._fed_at = now
            for pin, cycle in zip(self.pins, cycles, strict=True):
                pi.set_PWM_dutycycle(pin, cycle)
        except self._errors as error:
            raise HardwareError(
                f"pigpiod at {self.host}:{self.port} stopped answering: {error}"
            ) from None
        self._limp = False
        self._angles = angles

    def limp(self) -> None:
        if self._pi is None:
            return
        failed = []
        for pin in self.pins:
            try:
                self._pi.set_PWM_dutycycle(pin, 0)
            except self._errors as error:
                failed.append(f"GPIO {pin}: {error}")
        if failed:
            # Nothing more this process can do: the daemon's watchdog script turns them off.
            log.error("could not turn the servos off (%s)", "; ".join(failed))
        else:
            self._limp = True

    def close(self) -> None:
        if self._pi is None:
            return
        if not self._limp:
            self.limp()
        self._forget_script()
        self._drop()

    # -- what the servo calibration guide adjusts (`Servos`) ---------------------------------

    def shift_zero(self, joint: int, radians: float) -> None:
        servo = self._joint(joint)
        self._update(joint, neutral=servo.neutral - radians)

    def flip_direction(self, joint: int, at: float) -> None:
        servo = self._joint(joint)
        angles = np.zeros(12) if self._angles is None else self._angles.copy()
        angles[joint] = at
        held = servo_angles(self.calibration, angles)[joint]
        # The pulse at `held` stays: neutral' = 2·held − neutral with the direction reversed.
        self._update(joint, neutral=2 * held - servo.neutral, direction=-servo.direction)

    def save_calibration(self, path: Path) -> Path:
        save_calibration(self.calibration, path)
        return Path(path)

    def calibration_state(self) -> object:
        return self.calibration  # (immutable: each change makes a new one)

    def restore_calibration(self, state: object) -> None:
        if not isinstance(state, ServoCalibration):
            raise TypeError(f"not a calibration_state(): {type(state).__name__}")
        self.calibration = state

    # -- inside -----------------------------------------------------------------------------

    def _clipped(self, joints: np.ndarray, pulses: np.ndarray) -> None:
        """Say (the first time, then every thousandth) that a servo's own limit held a pulse:
        the joint is not where it was sent (on the Pupper, a knee servo's travel, which
        couples hip and knee, is what the robot file's joint ranges do not hold)."""
        self.clipped += 1
        if self.clipped == 1 or self.clipped % 1000 == 0:
            names = list(self.calibration.joints)
            held = ", ".join(f"{names[i]} {pulses[i]:.0f} µs" for i in joints[:4])
            log.warning("%d frame(s) with pulses at a servo's limit (%s)", self.clipped, held)

    def _joint(self, joint: int) -> JointServo:
        return list(self.calibration.joints.values())[joint]

    def _update(self, joint: int, **fields: float) -> None:
        name = list(self.calibration.joints)[joint]
        data = self.calibration.model_dump()
        data["joints"][name].update(fields)
        try:
            self.calibration = ServoCalibration.model_validate(data)
        except pydantic.ValidationError as error:
            raise HardwareError(
                f"{name}: " + describe_validation_error(error), field=f"joints.{name}"
            ) from None

    def _connected(self):
        if self._pi is None:
            raise HardwareError("the servos are not connected: open() first")
        return self._pi

    def _forget_script(self) -> None:
        if self._script is None or self._pi is None:
            return
        script, self._script = self._script, None
        try:
            self._pi.stop_script(script)
            self._pi.delete_script(script)
        except self._errors as error:
            log.warning("could not delete pigpiod script %d: %s", script, error)

    def _drop(self) -> None:
        pi, self._pi = self._pi, None
        with contextlib.suppress(*self._errors):
            pi.stop()
