"""Dynamixel X-series servos (`quadgait.hardware.dynamixel`) through the real dynamixel_sdk,
against a stand-in bus on a pseudo-terminal (tests/standins/dynamixel_bus.py): the packets on
the bus byte for byte, the safe start and stop, both watchdogs, and the calibration file.

Timing is only ever checked against generous deadlines: the machine is shared and slow at times.
"""

from __future__ import annotations

import math
import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from quadgait import gait as gait_module
from quadgait import motion, robots
from quadgait.hardware import ServoBackend, open_servos
from quadgait.hardware.dynamixel import (
    BUS_WATCHDOG,
    FEEDBACK,
    GOAL_POSITION,
    OPERATING_MODE,
    PROFILE_VELOCITY,
    TICKS,
    TORQUE_ENABLE,
    DynamixelServos,
    load_calibration,
    save_calibration,
    to_ticks,
)
from quadgait.hardware.servos import WATCHDOG, HardwareError, rest_pose
from standins.dynamixel_bus import (
    PING,
    SYNC_READ,
    SYNC_WRITE,
    WRITE,
    DynamixelBus,
    Packet,
    crc16,
    packet,
)

ROBOT = robots.load("go1")
EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "dynamixel-servos.yaml"
IDS = list(range(1, 13))
ZEROS = {"abductor": (2048, 2048), "hip": (1024, 3072), "knee": (3072, 1024)}
"""The test robot's zeros (left legs, right legs); the right legs' servos are mirrored."""
TICKS_PER_RAD = TICKS / (2 * math.pi)  # 651.8986...
MARGIN = 0.25
"""s allowed past a watchdog's time for it to act on this shared machine."""
BUS_WATCHDOG_TIME = 0.12
"""s: the servos' Bus Watchdog, one 20 ms unit past `ServoBackend`'s 100 ms (6 units)."""


def joints(torque_per_amp: float | None = None) -> dict:
    table = {}
    for index, name in enumerate(ROBOT.joint_names):
        leg, role = name.split("_")
        right = leg in ("fr", "rr")
        table[name] = {"id": index + 1, "direction": -1 if right else 1, "zero": ZEROS[role][right]}
        if torque_per_amp is not None:
            table[name]["torque_per_amp"] = torque_per_amp
    return table


def calibration_file(folder: Path, device: str, **changes) -> Path:
    data = {"robot": "go1", "device": device, "baud": 1_000_000, "protocol": 2.0}
    data["joints"] = joints()
    data.update(changes)
    path = folder / "servos.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def zeros_and_directions() -> tuple[np.ndarray, np.ndarray]:
    table = joints()
    return (
        np.array([table[n]["zero"] for n in ROBOT.joint_names], dtype=float),
        np.array([table[n]["direction"] for n in ROBOT.joint_names], dtype=float),
    )


def ticks_of(angles: np.ndarray) -> np.ndarray:
    return to_ticks(angles, *zeros_and_directions())


def goals(packets: list[Packet]) -> np.ndarray:
    """The goal positions (N, 12) of these goal sync writes, in joint order."""
    return np.array([[p.sync_values()[i] for i in IDS] for p in packets])


def standing() -> np.ndarray:
    return motion.standing_pose(ROBOT, gait_module.resolve(ROBOT.default_gait, ROBOT))


def steps_within_speed_limits(ticks: np.ndarray) -> bool:
    """Each goal within one frame's speed limit of the one before (1 tick for rounding)."""
    step = ROBOT.joint_array("max_speed").ravel() * ROBOT.motion_frame * TICKS_PER_RAD
    return bool(np.all(np.abs(np.diff(ticks, axis=0)) <= step * 1.001 + 1))


def limp(bus: DynamixelBus) -> bool:
    return all(servo.torque == 0 for servo in bus.servos.values())


@pytest.fixture(autouse=True, scope="module")
def patient_sdk():
    """The SDK waits for a status packet its USB adapter's latency timer twice over, plus
    2 ms: 34 ms (port_handler.LATENCY_TIMER, 16 ms, the FTDI default). The stand-in answers
    from a Python thread of this process, so on a loaded machine an answer can take longer
    than that to be scheduled (a CI run saw a Sync Read go unanswered under `pytest -n 2`,
    and the servos go limp for it), which is no property of a servo. Here the SDK waits
    100 ms twice over; every test of an unanswered packet still sees it go unanswered."""
    from dynamixel_sdk import port_handler

    usual = port_handler.LATENCY_TIMER
    port_handler.LATENCY_TIMER = 100
    yield
    port_handler.LATENCY_TIMER = usual


def wait_until(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.002)
    return condition()


@pytest.fixture
def bus():
    with DynamixelBus(IDS) as stand_in:
        yield stand_in


@pytest.fixture
def servos(bus, tmp_path):
    opened = DynamixelServos(load_calibration(calibration_file(tmp_path, bus.path), ROBOT))
    yield opened
    opened.limp()
    opened.close()


# -- the stand-in speaks Protocol 2.0 -----------------------------------------------------------


def test_the_stand_in_frames_packets_as_the_e_manuals_examples():
    # Protocol 2.0 e-manual: Ping ID 1, its status (XM430-W210, firmware 38), and the sync write
    # of 150 and 170 to Goal Position of ids 1 and 2.
    assert packet(1, PING) == bytes.fromhex("FFFFFD00 010300 01 194E")
    assert packet(1, 0x55, bytes([0x06, 0x04, 0x26]), error=0) == bytes.fromhex(
        "FFFFFD00 010700 55 00 060426 655D"
    )
    assert packet(0xFE, SYNC_WRITE, bytes.fromhex("7400 0400 0196000000 02AA000000")) == (
        bytes.fromhex("FFFFFD00 FE1100 83 7400 0400 0196000000 02AA000000 8287")
    )
    # FF FF FD inside a packet is stuffed to FF FF FD FD (and counted in the length).
    assert packet(1, 0x55, bytes.fromhex("FFFFFD00"), error=0)[7:13] == bytes.fromhex(
        "5500FFFFFDFD"
    )


def test_the_stand_in_computes_the_crc_as_the_sdk_does():
    from dynamixel_sdk import PacketHandler

    data = bytes(np.random.default_rng(1).integers(0, 256, 300, dtype=np.uint8))
    assert crc16(data) == PacketHandler(2.0).updateCRC(0, list(data), len(data))


# -- open, send, read --------------------------------------------------------------------------


def test_open_finds_every_servo_sets_position_control_and_leaves_torque_off(bus, tmp_path):
    bus.servos[5].table[OPERATING_MODE] = 1  # one left in velocity control
    servos = DynamixelServos(load_calibration(calibration_file(tmp_path, bus.path), ROBOT))
    servos.open()
    try:
        pings = bus.sent(PING)
        assert [p.id for p in pings] == IDS
        assert bus.packets.index(pings[-1]) < bus.packets.index(bus.sent(WRITE)[0])
        assert sorted(p.id for p in bus.sent(WRITE, TORQUE_ENABLE)) == IDS
        assert [p.id for p in bus.sent(WRITE, OPERATING_MODE)] == [5]  # EEPROM: only if needed
        assert sorted(p.id for p in bus.sent(WRITE, BUS_WATCHDOG)) == IDS  # cleared
        assert sorted(p.id for p in bus.sent(WRITE, PROFILE_VELOCITY)) == IDS
        assert all(s.mode == 3 and s.torque == 0 for s in bus.servos.values())
        assert bus.sent(SYNC_WRITE, GOAL_POSITION) == []
        assert servos.models == dict.fromkeys(ROBOT.joint_names, "XM430-W350")
    finally:
        servos.close()


def test_the_goals_go_out_as_one_sync_write_byte_for_byte(bus, servos):
    servos.open()
    pi = np.pi
    angles = np.array(
        [0.0, pi / 2, -pi / 2, 0.1, pi / 4, -3 * pi / 4, -pi / 4, 0.0, -pi / 2, pi / 8, pi, -pi / 2]
    )
    servos.send(angles)
    # ticks = zero + direction · angle · 4096/2π, by hand (4096/2π = 651.9 ticks/rad):
    expected = (
        "01 00080000"  # fl_abductor: 2048 + 0                        = 2048 = 0x0800
        "02 00080000"  # fl_hip:      1024 + π/2 → +1024              = 2048
        "03 00080000"  # fl_knee:     3072 − π/2 → −1024              = 2048
        "04 BF070000"  # fr_abductor: 2048 − 0.1 · 651.9 = 1982.8     → 1983 = 0x07BF
        "05 000A0000"  # fr_hip:      3072 − π/4 → −512               = 2560 = 0x0A00
        "06 000A0000"  # fr_knee:     1024 − (−3π/4) → +1536          = 2560
        "07 00060000"  # rl_abductor: 2048 − π/4 → −512               = 1536 = 0x0600
        "08 00040000"  # rl_hip:      1024 + 0                        = 1024 = 0x0400
        "09 00080000"  # rl_knee:     3072 − 1024                     = 2048
        "0A 00070000"  # rr_abductor: 2048 − π/8 → −256               = 1792 = 0x0700
        "0B 00040000"  # rr_hip:      3072 − π → −2048                = 1024
        "0C 00080000"  # rr_knee:     1024 + 1024                     = 2048
    )
    # FE broadcast, length 12 · 5 + 7 = 67 = 0x43, SYNC_WRITE 0x83, address 116 = 0x74, 4 bytes
    body = bytes.fromhex("FFFFFD00 FE 4300 83 7400 0400" + expected)
    [written] = bus.sent(SYNC_WRITE, GOAL_POSITION)
    assert written.raw == body + crc16(body).to_bytes(2, "little")
    # The first send turns torque on after the goals (one sync write), so nothing jumps.
    [torque_on] = bus.sent(SYNC_WRITE, TORQUE_ENABLE)
    assert torque_on.time >= written.time and torque_on.sync_values() == dict.fromkeys(IDS, 1)
    landed = [2048, 2048, 2048, 1983, 2560, 2560, 1536, 1024, 2048, 1792, 1024, 2048]
    assert [s.goal for s in bus.servos.values()] == landed
    assert all(s.torque == 1 for s in bus.servos.values())


def test_positions_and_currents_come_back_in_one_sync_read(bus, tmp_path):
    path = calibration_file(tmp_path, bus.path, joints=joints(torque_per_amp=2.0))
    servos = DynamixelServos(load_calibration(path, ROBOT))
    servos.open()
    try:
        bus.servos[1].position, bus.servos[1].current = 2048 + 512, 100  # fl_abductor: +π/4
        bus.servos[4].position, bus.servos[4].current = 2048 + 512, 100  # fr_abductor, mirrored
        # Current −1 (FF FF) then a velocity whose low byte is FD: the servo stuffs FF FF FD.
        bus.servos[2].current, bus.servos[2].velocity = -1, 0xFD
        before = len(bus.packets)
        measured = servos.positions()
        torques = servos.torques()
        [read] = [p for p in bus.packets[before:] if p.sender == "host"]
        assert (read.instruction, read.params[:4]) == (SYNC_READ, bytes.fromhex("7E00 0A00"))
        assert list(read.params[4:]) == IDS and FEEDBACK == (126, 10)
        assert b"\xff\xff\xfd\xfd" in next(p for p in bus.packets[before:] if p.id == 2).raw
        # The others at 2048: abductors 0, hips (2048 − 1024) → π/2, knees −π/2 (both sides).
        legs = np.tile([0.0, np.pi / 2, -np.pi / 2], 4)
        legs[[0, 3]] = np.pi / 4, -np.pi / 4
        assert measured == pytest.approx(legs, abs=1e-12)
        # torque = direction · current · 2.69 mA (XM430-W350) · 2.0 N·m/A
        assert torques[0] == pytest.approx(100 * 2.69e-3 * 2.0)
        assert torques[3] == pytest.approx(-100 * 2.69e-3 * 2.0)
        assert torques[1] == pytest.approx(-1 * 2.69e-3 * 2.0)
    finally:
        servos.close()


def test_without_torque_constants_no_torques_are_reported(servos):
    servos.open()
    assert servos.positions() is not None and servos.torques() is None


def test_a_non_finite_angle_is_refused_before_the_bus(bus, servos):
    servos.open()
    angles = np.zeros(12)
    angles[2] = np.nan
    with pytest.raises(HardwareError, match="fl_knee"):
        servos.send(angles)
    bus.settle()
    assert bus.sent(SYNC_WRITE) == []


def test_a_servo_that_does_not_answer_the_ping_is_named(tmp_path):
    with DynamixelBus([i for i in IDS if i != 6]) as bus:
        servos = DynamixelServos(load_calibration(calibration_file(tmp_path, bus.path), ROBOT))
        with pytest.raises(HardwareError, match=r"servo 6 \(fr_knee\) does not answer") as error:
            servos.open()
        assert error.value.field == "joints.fr_knee.id"
        bus.settle()
        assert bus.sent(WRITE) == [] and bus.sent(SYNC_WRITE) == []  # nothing else was sent
        assert servos._port is None  # the port was let go


def test_a_model_whose_control_table_is_unknown_is_refused(tmp_path):
    with DynamixelBus(IDS, model=1130) as bus:  # an XM540-W270
        servos = DynamixelServos(load_calibration(calibration_file(tmp_path, bus.path), ROBOT))
        with pytest.raises(HardwareError, match="model 1130") as error:
            servos.open()
        assert error.value.field == "joints.fl_abductor.id"


def test_a_missing_dynamixel_sdk_says_how_to_install_it(servos, monkeypatch):
    monkeypatch.setitem(sys.modules, "dynamixel_sdk", None)
    with pytest.raises(HardwareError, match=r"pip install 'quadgait\[dynamixel\]'"):
        servos.open()


# -- through ServoBackend: safe start, guard, safe stop ------------------------------------------


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """One robot's life on the stand-in bus: a safe start from a pose near the rest pose, three
    loop frames (the second with a NaN), and the safe stop. Yields the bus and what happened."""
    where = ticks_of(rest_pose(ROBOT)) + np.tile([15, -20, 25], 4)  # not quite the rest pose
    with DynamixelBus(IDS, positions=dict(zip(IDS, where.tolist(), strict=True))) as bus:
        folder = tmp_path_factory.mktemp("dynamixel")
        servos = open_servos("dynamixel", calibration_file(folder, bus.path), ROBOT)
        # The frames here are stepped by the test, with checks between them: on a loaded machine
        # that can take longer than 100 ms, which is not what this session is about (the
        # watchdog's own tests below keep 100 ms).
        backend = ServoBackend(ROBOT, servos, watchdog=2.0)
        target = standing()
        backend.start(target)
        bus.settle()
        started = len(bus.packets)
        with_nan = target.copy()
        with_nan[2] = np.nan  # fl_knee
        frames = []
        for frame in (target, with_nan, target):
            before = len(bus.packets)
            backend.write(frame)
            backend.read()
            bus.settle()
            frames.append(bus.packets[before:])
        looped = len(bus.packets)
        backend.close()
        bus.settle()
        yield {
            "bus": bus,
            "where": where,
            "standing": target,
            "start": bus.packets[:started],
            "frames": frames,
            "stop": bus.packets[looped:],
            "servos": servos,
        }


def _goal_writes(packets: list[Packet]) -> list[Packet]:
    return [p for p in packets if p.instruction == SYNC_WRITE and p.address == GOAL_POSITION]


def test_the_safe_start_reads_the_joints_then_moves_within_the_speed_limits(session):
    start, where = session["start"], session["where"]
    writes = _goal_writes(start)
    first_read = next(p for p in start if p.instruction == SYNC_READ and p.address == 126)
    assert start.index(first_read) < start.index(writes[0])  # where the joints are, first
    ticks = goals(writes)
    assert steps_within_speed_limits(np.vstack([where, ticks]))  # from there, within the limits
    assert np.abs(ticks[-1] - ticks_of(session["standing"])).max() <= 1  # to the standing pose
    torque_on = [p for p in start if p.instruction == SYNC_WRITE and p.address == TORQUE_ENABLE]
    assert len(torque_on) == 1 and torque_on[0].time >= writes[0].time
    assert start.index(torque_on[0]) > start.index(writes[0])  # torque on after the first goals


def test_a_nan_target_keeps_its_joints_last_goal_on_the_bus(session):
    first, with_nan, _ = (goals(_goal_writes(frame))[-1] for frame in session["frames"])
    assert with_nan[2] == first[2]  # fl_knee held where it was
    assert np.array_equal(with_nan, first)  # the others: the same standing pose


def test_each_loop_frame_is_one_sync_write_and_one_sync_read(session):
    for index, frame in enumerate(session["frames"]):
        kinds = [(p.instruction, p.address) for p in frame if p.sender == "host"]
        if index == 0:  # the hold before the loop's first frame may have resent the pose
            kinds = kinds[-2:]
        if kinds[:1] == [(SYNC_READ, BUS_WATCHDOG)]:  # the look at the watchdogs, 4 a second
            kinds = kinds[1:]
        assert kinds == [(SYNC_WRITE, GOAL_POSITION), (SYNC_READ, 126)]


def test_the_safe_stop_lies_down_then_turns_torque_off_on_all_twelve(session):
    stop, bus = session["stop"], session["bus"]
    writes = _goal_writes(stop)
    before = goals(_goal_writes(session["frames"][-1]))[-1]
    ticks = goals(writes)
    assert steps_within_speed_limits(np.vstack([before, ticks]))
    assert np.abs(ticks[-1] - ticks_of(rest_pose(ROBOT))).max() <= 1  # the lie motion's end
    [off] = [p for p in stop if p.instruction == SYNC_WRITE and p.address == TORQUE_ENABLE]
    assert off.sync_values() == dict.fromkeys(IDS, 0)
    assert stop.index(off) > stop.index(writes[-1])
    assert limp(bus)
    [disarm] = [p for p in stop if p.instruction == SYNC_WRITE and p.address == BUS_WATCHDOG]
    assert disarm.sync_values() == dict.fromkeys(IDS, 0) and session["servos"]._port is None


def test_a_stalled_loop_turns_torque_off_within_the_watchdog(tmp_path):
    where = ticks_of(rest_pose(ROBOT))
    with DynamixelBus(IDS, positions=dict(zip(IDS, where.tolist(), strict=True))) as bus:
        servos = open_servos("dynamixel", calibration_file(tmp_path, bus.path), ROBOT)
        backend = ServoBackend(ROBOT, servos)
        backend.start(standing())
        try:
            for _ in range(3):
                backend.write(standing())
                backend.read()
            # ... and the loop stops calling write.
            assert wait_until(lambda: backend.fault is not None and limp(bus), WATCHDOG + 2.0)
        finally:
            backend.close()  # after a fault: no lying down, the servos stay limp
        bus.settle()
        writes = _goal_writes(bus.packets)
        off = next(p for p in bus.sent(SYNC_WRITE, TORQUE_ENABLE) if p.sync_values()[1] == 0)
        assert bus.packets.index(writes[-1]) < bus.packets.index(off)  # no goal after it
        # By the backend's own clock the loop was quiet for longer than the watchdog's limit ...
        quiet = re.search(r"no frame reached the servos for (\d+) ms", backend.fault)
        assert quiet and int(quiet[1]) >= WATCHDOG * 1000, backend.fault
        # ... and so the servos saw it. (The stand-in stamps a packet when it gets round to
        # reading it: on a loaded machine, up to tens of ms late, and later for one packet than
        # for the next; a suite on four workers on two cores saw 88 ms here.)
        assert WATCHDOG - 0.05 <= off.time - writes[-1].time <= WATCHDOG + MARGIN
        assert limp(bus)


CONTROL_LOOP = """
import sys, time
from dynamixel_sdk import port_handler
from quadgait import gait, motion, robots
port_handler.LATENCY_TIMER = 100  # as `patient_sdk` above: the stand-in answers from a thread
from quadgait.hardware import ServoBackend, open_servos
robot = robots.load("go1")
backend = ServoBackend(robot, open_servos("dynamixel", sys.argv[1], robot))
pose = motion.standing_pose(robot, gait.resolve(robot.default_gait, robot))
backend.start(pose)
for frame in range(10**9):
    backend.write(pose)
    backend.read()
    if frame == 10:
        print("walking", flush=True)
    time.sleep(robot.motion_frame)
"""


def _walk_and_kill(bus: DynamixelBus, path: Path) -> float:
    """Run CONTROL_LOOP on `bus` until it walks, kill it with SIGKILL; when it was killed."""
    loop = subprocess.Popen(
        [sys.executable, "-c", CONTROL_LOOP, str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        ready, _, _ = select.select([loop.stdout], [], [], 60.0)
        assert ready and loop.stdout.readline().strip() == "walking"
        time.sleep(0.2)
    finally:
        os.kill(loop.pid, signal.SIGKILL)
        killed = time.monotonic()
        loop.wait()
    return killed


def test_a_killed_process_leaves_the_servos_holding_by_their_bus_watchdog(tmp_path):
    where = ticks_of(rest_pose(ROBOT))
    for attempt in range(3):
        with DynamixelBus(IDS, positions=dict(zip(IDS, where.tolist(), strict=True))) as bus:
            folder = tmp_path / f"try-{attempt}"
            folder.mkdir()
            path = calibration_file(folder, bus.path)
            killed = _walk_and_kill(bus, path)
            # A loop that the loaded machine (the whole suite on two cores) left unscheduled
            # for 120 ms before the kill tripped the watchdog then, rightly; such a run cannot
            # show what the kill does, and is walked again (at most three times).
            early = [s for s in bus.servos.values() if (s.watchdog_fired_at or killed) < killed]
            if early and attempt < 2:
                continue
            assert not early, f"the bus watchdog fired before each of 3 kills ({len(early)})"
            _holding_after_the_kill(bus, path, killed)
            return


def _holding_after_the_kill(bus: DynamixelBus, path: Path, killed: float) -> None:
    servos = bus.servos.values()
    assert [p.params[2] for p in bus.sent(WRITE, BUS_WATCHDOG)][-12:] == [6] * 12
    assert wait_until(lambda: all(s.watchdog_fired_at for s in servos), 2.0)
    for servo in servos:
        # Bus Watchdog(98) = 6 × 20 ms: it stops after 120 ms without a packet ...
        quiet = servo.watchdog_fired_at - servo.heard_at
        assert BUS_WATCHDOG_TIME < quiet <= BUS_WATCHDOG_TIME + MARGIN
        assert servo.watchdog_fired_at - killed <= BUS_WATCHDOG_TIME + MARGIN
        # ... and, as the e-manual says, holds where it is with torque on (not limp), its
        # watchdog reading -1 and its goals read-only.
        assert servo.torque == 1 and servo.watchdog == -1
        assert abs(servo.goal - servo.position) <= 1
    # The next start clears the watchdog: goals are taken again.
    held = [s.goal for s in servos]
    restarted = DynamixelServos(load_calibration(path, ROBOT))
    restarted.open()
    assert all(s.watchdog == 0 for s in servos)
    restarted.send(restarted.positions() + 0.01)  # 6.5 ticks on from where each holds
    assert all(abs(s.goal - h) >= 6 for s, h in zip(servos, held, strict=True))
    restarted.limp()
    restarted.close()


def test_a_bus_watchdog_that_fires_while_frames_flow_is_found_and_reported(bus, servos):
    # bench_hardware saw it on a loaded machine: a few late frames, and the servos held and
    # ignored every goal while the loop walked on. Here one servo's watchdog fires by itself.
    backend = ServoBackend(ROBOT, servos, sleep=lambda _: None)
    backend.start(standing())
    try:
        bus.servos[5].table[BUS_WATCHDOG] = 0xFF  # -1: fired
        deadline = time.monotonic() + 5.0
        while backend.fault is None and time.monotonic() < deadline:
            backend.write(standing())
            backend.read()
            time.sleep(ROBOT.motion_frame)
        assert backend.fault is not None and "fr_hip" in backend.fault, backend.fault
        assert limp(bus)
    finally:
        backend.close()


def test_after_a_hang_a_fired_bus_watchdog_is_found_and_the_servos_go_limp(bus, servos):
    servos.open()
    servos.arm_watchdog(WATCHDOG)
    here = servos.positions()
    servos.send(here)
    time.sleep(BUS_WATCHDOG_TIME + MARGIN)  # the process hangs: the servos stop and hold
    assert all(s.watchdog == -1 and s.torque == 1 for s in bus.servos.values())
    with pytest.raises(HardwareError, match="bus watchdog of fl_abductor, fl_hip"):
        servos.send(here)  # would be ignored by every servo: a Sync Write has no answer
    assert limp(bus)


# -- the calibration file ----------------------------------------------------------------------


def _changed(**joint_changes):
    def change(data: dict) -> None:
        for name, fields in joint_changes.items():
            data["joints"][name].update(fields)

    return change


BROKEN = {
    "a joint missing": (lambda d: d["joints"].pop("rr_knee"), "joints.rr_knee", "missing"),
    "an unknown joint": (
        lambda d: d["joints"].update(tail={"id": 20, "direction": 1, "zero": 2048}),
        "joints.tail",
        "no such joint",
    ),
    "a duplicate id": (_changed(fr_hip={"id": 1}), "joints.fr_hip.id", "fl_abductor"),
    "a NaN zero": (_changed(fl_knee={"zero": math.nan}), "joints.fl_knee.zero", "finite"),
    "a zero past 4095": (_changed(fl_knee={"zero": 4096}), "joints.fl_knee.zero", "4095"),
    "an id past 252": (_changed(fl_hip={"id": 253}), "joints.fl_hip.id", "252"),
    "a direction of 0": (_changed(fl_hip={"direction": 0}), "joints.fl_hip.direction", "-1"),
    "a NaN torque constant": (
        _changed(fl_hip={"torque_per_amp": math.nan}),
        "joints.fl_hip.torque_per_amp",
        "finite",
    ),
    "a torque constant for one joint only": (
        _changed(fl_abductor={"torque_per_amp": 1.5}),
        "joints.fl_hip.torque_per_amp",
        "all twelve",
    ),
    "a range beyond the servo's turn": (
        _changed(fl_hip={"zero": 2048}),  # up to 2048 + 4.501 rad · 651.9 = 4982 ticks
        "joints.fl_hip.zero",
        "zero 447..1161",
    ),
    "a baud rate the servos lack": (lambda d: d.update(baud=12345), "baud", "4,000,000"),
    "4.5 Mbps, which the SDK refuses": (lambda d: d.update(baud=4_500_000), "baud", "allowed"),
    "protocol 1.0": (lambda d: d.update(protocol=1.0), "protocol", "Protocol 2.0"),
    "no device": (lambda d: d.pop("device"), "device", "required"),
    "an unknown field": (lambda d: d.update(timeout=3), "timeout", "not permitted"),
    "another robot's file": (lambda d: d.update(robot="ers210"), "robot", "not the go1"),
}


@pytest.mark.parametrize("case", BROKEN, ids=list(BROKEN))
def test_a_broken_calibration_file_is_refused_naming_its_field(case, tmp_path):
    change, field, words = BROKEN[case]
    data = yaml.safe_load(calibration_file(tmp_path, "/dev/does-not-exist").read_text())
    change(data)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(HardwareError) as error:
        load_calibration(path, ROBOT)
    assert error.value.field == field
    assert words in str(error.value) and str(path) in str(error.value)


@pytest.mark.parametrize(
    ("text", "field"), [("joints: [1, 2", "file"), ("- 1\n- 2\n", "calibration")]
)
def test_a_file_that_is_not_a_calibration_is_refused(text, field, tmp_path):
    path = tmp_path / "servos.yaml"
    path.write_text(text)
    with pytest.raises(HardwareError) as error:
        load_calibration(path, ROBOT)
    assert error.value.field == field


def test_a_calibration_is_saved_atomically_and_reads_back_the_same(tmp_path):
    calibration = load_calibration(calibration_file(tmp_path, "/dev/ttyUSB0"), ROBOT)
    saved = save_calibration(calibration, tmp_path / "out" / "servos.yaml")
    assert load_calibration(saved, ROBOT) == calibration
    assert [p.name for p in saved.parent.iterdir()] == ["servos.yaml"]  # no temporary left


def test_calibrating_by_hand_moves_the_zero_and_flips_keeping_the_servo_still(tmp_path):
    servos = DynamixelServos(load_calibration(calibration_file(tmp_path, "/dev/null"), ROBOT))
    servos.shift_zero(4, np.radians(9.0))  # fr_hip, mirrored: a nudge of +9° = −102 ticks
    assert servos.calibration.joints["fr_hip"].zero == 3072 - 102
    at = np.pi / 2
    before = to_ticks(at, servos._zero[4], servos._direction[4])
    servos.flip_direction(4, at)
    assert servos.calibration.joints["fr_hip"].direction == 1
    assert to_ticks(at, servos._zero[4], servos._direction[4]) == before


def test_the_example_file_is_a_calibration_for_the_go1():
    calibration = load_calibration(EXAMPLE, ROBOT)
    assert list(calibration.joints) == list(ROBOT.joint_names)
    assert len({joint.id for joint in calibration.joints.values()}) == 12
