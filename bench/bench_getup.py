"""Benchmark: does a fallen simulated robot get up by itself? 100 falls, pushed while walking.

Run:  nice -n 19 .venv/bin/python bench/bench_getup.py [--falls 100] [--seed 0] [--json F]

Each run is one simulated ERS-210 under one condition of the robust set
(`quadgait.sim.conditions.ROBUST_CONDITIONS`, in turn: physics time steps 1 and 2 ms, floor
frictions 0.6-1.2, flat, bumpy, ridged and mixed floors drawn from the run's seed, servo gains
±30% and latency ±1 frame), walking its default gait at a random command for a random 1-2 s,
then pushed on the torso (`xfrc_applied`: a horizontal force at a random bearing, at the
torso's centre plus a random height offset, for 0.1 s) until it falls; a push that does not
fell it is repeated 1 s later, 40% harder. From then on nothing but the robot's own control
acts: `quadgait.conductor` sees the fall (`measure.has_fallen` while walking, or the tilt),
lets the body come to rest, plays the get-up that fits how it lies and stands.

Measured per fall, from the frame the fall was seen: how it lay when the get-up started (side,
back, or nose down on its head (front); mirrored where it lay turned to its left; or upright
enough for `stand`), the get-ups tried, and whether and when it was *up*: back to walking
after the get-up and the move to the gait's standing pose, upright (roll and pitch within 20°),
not fallen by the walk's measure, and at least three paws bearing load: a body holding a
four-legged pose on an uneven floor rests on three of them, as a four-legged table does (runs
found robots standing level at their standing height for 10 s and more with one paw light on
ridged and mixed floors). The stricter measure, all four paws bearing load (this bench's until
2026-12-24), is given beside it. The summary: the share up within 3 s (the issue's aim: 95%)
and within the run's limit, the times' median and 90th percentile, and the share per lying
pose. Figures are printed, never asserted by the tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import gait as gait_module
from quadgait import measure, motion, robots
from quadgait.backend import BodyState
from quadgait.command import Command
from quadgait.conductor import Conductor, Phase
from quadgait.engine import Engine
from quadgait.posture import yaw_roll_pitch
from quadgait.sim.body import SimulatedBodies
from quadgait.sim.conditions import ROBUST_CONDITIONS
from quadgait.sim.model import Variation

AIM = 3.0
"""s from the fall to up: the issue's aim (95% of falls)."""
LIMIT = 20.0
"""s after the fall a run is given to get up."""
PUSH_SECONDS = 0.1
PUSH_FORCE = (6.0, 10.0)
"""N: the first push's range (the ERS-210 weighs about 1.4 kg: 0.4-0.7 of its weight)."""
UPRIGHT = np.radians(20.0)


@dataclass
class Fall:
    run: int
    condition: str
    command: list[float]
    pushes: int
    lying: str
    get_ups: list[str]
    attempts: int
    up: bool
    seconds: float | None
    """s from the fall seen to up (None: not up within LIMIT)."""
    seconds_all_four: float | None
    """... to up with all four paws bearing load (the stricter measure)."""


class Run:
    """One robot of the batch: its engine, conductor and the bench's own state."""

    def __init__(self, number: int, robot, gait, rng: np.random.Generator) -> None:
        self.number = number
        self.engine = Engine(robot, gait)
        self.conductor = Conductor(robot, self.engine)
        self.command = Command(
            float(rng.uniform(-0.05, 0.15)), float(rng.uniform(-0.05, 0.05)),
            float(rng.uniform(-0.4, 0.4)),
        )  # fmt: skip
        self.conductor.set_command(self.command)
        self.push_at = float(rng.uniform(1.0, 2.0))
        self.force = float(rng.uniform(*PUSH_FORCE))
        self.pushes = 0
        self.push_until = -1.0
        self.push: np.ndarray = np.zeros(6)
        self.fell_at: float | None = None
        self.lying = ""
        self.get_ups: list[str] = []
        self.up_at: float | None = None
        self.up_all_four_at: float | None = None

    def next_push(self, rng: np.random.Generator, now: float) -> None:
        bearing = rng.uniform(0, 2 * np.pi)
        direction = np.array([np.cos(bearing), np.sin(bearing), 0.0])
        force = direction * self.force * (1.4**self.pushes)
        lever = np.array([0.0, 0.0, rng.uniform(0.0, 0.05)])  # above the torso's centre
        self.push = np.r_[force, np.cross(lever, force)]
        self.pushes += 1
        self.push_until = now + PUSH_SECONDS
        self.push_at = now + 1.0


def how_it_lies(robot, torso: np.ndarray) -> str:
    how = motion.lying(torso)
    if how is None:
        return "upright enough (stand)"
    name = motion.get_up(robot, torso).name
    return f"{how} (left: mirrored)" if name.endswith("(mirrored)") else how


def up(state_torso: np.ndarray, contacts: np.ndarray, fallen: bool, paws: int = 3) -> bool:
    """Upright, not fallen, and at least `paws` paws bearing load (`contacts`: 4 booleans)."""
    _, roll, pitch = yaw_roll_pitch(state_torso[3:7])
    upright = abs(roll) < UPRIGHT and abs(pitch) < UPRIGHT
    return bool(not fallen and upright and int(contacts.sum()) >= paws)


def run_chunk(robot, gait, numbers: list[int], seed: int, threads: int) -> list[Fall]:
    count = len(ROBUST_CONDITIONS)
    conditions = [ROBUST_CONDITIONS[number % count] for number in numbers]
    variations = [
        condition.variation(robot, Variation(), seed * 1000 + number)
        for condition, number in zip(conditions, numbers, strict=True)
    ]
    body = SimulatedBodies(robot, variations, threads=threads)
    rng = np.random.default_rng(seed * 1000 + numbers[0])
    runs = [Run(number, robot, gait, rng) for number in numbers]
    body.stand(np.array([run.engine.targets for run in runs]))
    push = body.batch.bind("xfrc_applied")
    torso_id = body.models[0].body("torso").id
    load = measure.load_threshold(robot)
    frame = body.frame
    states: list = [None] * len(runs)
    frames = round((2.0 + 4 * 1.0 + LIMIT) / frame)
    for index in range(frames):
        now = index * frame
        targets = np.empty((len(runs), 12))
        for row, run in enumerate(runs):
            targets[row] = run.conductor.step(states[row])
        body.write(targets)
        for row, run in enumerate(runs):
            if run.fell_at is None and now >= run.push_at and run.pushes < 5:
                run.next_push(rng, now)
            push[row, torso_id] = run.push if now < run.push_until else 0.0
        body.step()
        torsos, touch = body.torso, body.touch[:, :4] > load
        fallen = measure.has_fallen(torsos, body.stand_height)
        done = True
        for row, run in enumerate(runs):
            states[row] = BodyState(
                joints=body.joints[row].copy(), torso=torsos[row].copy(),
                contacts=touch[row].copy(), fallen=bool(fallen[row]),
            )  # fmt: skip
            conductor = run.conductor
            if run.fell_at is None and conductor.falls:
                run.fell_at = now
            if conductor.phase is Phase.GETTING_UP and (
                not run.get_ups or len(run.get_ups) < conductor.attempts
            ):
                if not run.get_ups:
                    run.lying = how_it_lies(robot, torsos[row])
                run.get_ups.append(conductor.name or "?")
            if run.fell_at is not None and conductor.phase is Phase.WALKING:
                if run.up_at is None and up(torsos[row], touch[row], bool(fallen[row])):
                    run.up_at = now
                if run.up_all_four_at is None and up(
                    torsos[row], touch[row], bool(fallen[row]), paws=4
                ):
                    run.up_all_four_at = now
            waiting = run.up_at is None or run.up_all_four_at is None
            if waiting and (run.fell_at is None or now - run.fell_at < LIMIT):
                done = False
        if done:
            break
    results = []
    for run, condition in zip(runs, conditions, strict=True):
        seconds = None if run.up_at is None or run.fell_at is None else run.up_at - run.fell_at
        four = run.up_all_four_at
        seconds_four = None if four is None or run.fell_at is None else four - run.fell_at
        lying = run.lying or ("never fell" if run.fell_at is None else "?")
        command = [run.command.vx, run.command.vy, run.command.wz]
        results.append(
            Fall(
                run.number, condition.describe(), command, run.pushes, lying, run.get_ups,
                run.conductor.attempts, run.up_at is not None, seconds, seconds_four,
            )
        )  # fmt: skip
    return results


def summary(falls: list[Fall]) -> dict:
    fell = [fall for fall in falls if fall.lying != "never fell"]
    times = np.array([fall.seconds for fall in fell if fall.seconds is not None])
    by_pose: dict[str, dict] = {}
    for fall in fell:
        entry = by_pose.setdefault(fall.lying, {"falls": 0, "up": 0, "up_within_aim": 0})
        entry["falls"] += 1
        entry["up"] += fall.up
        entry["up_within_aim"] += bool(fall.up and fall.seconds <= AIM)
    return {
        "runs": len(falls),
        "falls": len(fell),
        "up_within_aim": sum(bool(f.up and f.seconds <= AIM) for f in fell) / max(1, len(fell)),
        "up_within_limit": sum(f.up for f in fell) / max(1, len(fell)),
        "all_four_paws_up_within_aim": sum(
            f.seconds_all_four is not None and f.seconds_all_four <= AIM for f in fell
        )
        / max(1, len(fell)),
        "all_four_paws_up_within_limit": sum(f.seconds_all_four is not None for f in fell)
        / max(1, len(fell)),
        "seconds_median": float(np.median(times)) if len(times) else None,
        "seconds_p90": float(np.percentile(times, 90)) if len(times) else None,
        "seconds_max": float(times.max()) if len(times) else None,
        "by_lying_pose": by_pose,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--falls", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--chunk", type=int, default=25, help="robots simulated at once")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", help="write every fall and the summary to this file")
    arguments = parser.parse_args()
    robot = robots.load("ers210")
    gait = gait_module.resolve(robot.default_gait, robot)
    started = time.monotonic()
    falls: list[Fall] = []
    numbers = list(range(arguments.falls))
    for first in range(0, len(numbers), arguments.chunk):
        chunk = numbers[first : first + arguments.chunk]
        falls += run_chunk(robot, gait, chunk, arguments.seed, arguments.threads)
        print(f"{len(falls)}/{len(numbers)} runs, {time.monotonic() - started:.0f} s", flush=True)
    result = {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
        "command": " ".join(sys.argv),
        "wall_seconds": time.monotonic() - started,
        "summary": summary(falls),
        "falls": [asdict(fall) for fall in falls],
    }
    print(json.dumps(result["summary"], indent=1))
    for fall in falls:
        if not (fall.up and fall.seconds <= AIM):
            print(
                f"run {fall.run}: {fall.condition}; lay {fall.lying}; get-ups {fall.get_ups}; "
                + (f"up after {fall.seconds:.2f} s" if fall.up else "not up")
            )
    if arguments.json:
        Path(arguments.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
