"""Which trials teach the odometry, and how wrong is it on them? Calibration trials in simulation.

A trial walks one simulated robot at one constant command for a few seconds (after settling)
and keeps what its body did: the velocity `quadgait.measure` finds, and the torso's path.
Commands are spread over the gait's step-limit region — a random direction in (vx, vy, wz),
scaled to a random share of the largest command the step limits allow along it — so that all
three components combine; every `AXIS_EVERY`-th fitting trial walks along one axis alone, the
region's ends that random directions seldom reach. Held-out trials come in four kinds:
straight (vx), sideways (vy), turning (wz) and composite (all three), from a seed the fitting
never sees.

The odometry error of a trial: start the dead reckoning at the body's stride-averaged pose when
the window begins, integrate the calibrated velocity of the applied command, and compare with
where the body really is (stride-averaged) when it ends — the distance between the two, and
the heading difference.
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadgait.calibration import Calibration
from quadgait.feasibility import largest_command, step_limits
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.measure import body_velocity
from quadgait.odometry import dead_reckoning
from quadgait.posture import yaw_roll_pitch
from quadgait.robots import Robot
from quadgait.sim.model import Variation
from quadgait.sim.run import walk_batch

KINDS = ("straight", "sideways", "turning", "composite")
UNITS = {"straight": (1, 0, 0), "sideways": (0, 1, 0), "turning": (0, 0, 1)}
AXIS_EVERY = 4
"""Every 4th fitting trial walks along one axis (straight, sideways, turning in turn): with
composite trials alone, 120-240 of them, the calibrated ers210-fast walked straight 9.9-10.7%
off its distance, with a quarter along the axes 3.9-5.3%; composite motion of ers210-trot a
little worse (6.2% against 5.0% at 60 trials; docs/performance.md)."""
SHARE = (0.3, 1.0)
"""Each trial's command: this range of shares of the largest command along its direction."""
HELD_OUT_SEED_OFFSET = 7_919
"""Held-out trials are drawn from seed + this, never from the fitting trials' seed."""


@dataclass
class Trial:
    """One trial: its kind, the commanded and applied command, and the torso's poses (T, 7) a
    frame apart through the measured window, which spans whole gait periods."""

    kind: str
    commanded: np.ndarray
    applied: np.ndarray
    torso: np.ndarray
    frame: float
    period: float
    fell: bool

    @cached_property
    def measured(self) -> np.ndarray:
        """The body's velocity over the window (`quadgait.measure.body_velocity`): whole gait
        periods, so that the stride's sway cancels."""
        time = np.arange(len(self.torso)) * self.frame
        return np.array(body_velocity(self.torso, time))

    @cached_property
    def distance(self) -> float:
        """The path the body travelled in the window, m."""
        return float(np.linalg.norm(np.diff(self.torso[:, :2], axis=0), axis=1).sum())

    @cached_property
    def turned(self) -> float:
        """How far it turned in the window, rad."""
        return float(abs(self._yaw[-1] - self._yaw[0]))

    @cached_property
    def _yaw(self) -> np.ndarray:
        return np.unwrap(yaw_roll_pitch(self.torso[:, 3:7])[0])

    @property
    def _stride(self) -> int:
        return max(1, round(self.period / self.frame))

    def _stride_pose(self, frames: slice) -> tuple[float, float, float]:
        """The body's pose averaged over one gait period: where it is, its stride's sway aside."""
        xy = self.torso[frames, :2].mean(axis=0)
        return float(xy[0]), float(xy[1]), float(self._yaw[frames].mean())

    @property
    def smoothed(self) -> np.ndarray:
        """The body's path (x, y) averaged over one gait period at each frame: its k-th point
        the mean over frames k to k + period, beside the odometry's k-th pose (`reckoned`)."""
        kernel = np.ones(self._stride) / self._stride
        return np.stack([np.convolve(self.torso[:, i], kernel, "valid") for i in (0, 1)], -1)

    def reckoned(self, calibration: Calibration) -> np.ndarray:
        """The odometry's poses (x, y, yaw; one a frame) through `calibration`, started at the
        body's stride-averaged pose over the window's first gait period."""
        pose = self._stride_pose(slice(0, self._stride))
        velocity = tuple(float(v) for v in calibration.velocity(self.applied))
        poses = [pose]
        for _ in range(len(self.torso) - self._stride):
            pose = dead_reckoning(pose, velocity, self.frame)
            poses.append(pose)
        return np.array(poses)

    def error(self, calibration: Calibration) -> tuple[float, float]:
        """Odometry through `calibration` against the body: (position error m, heading error
        rad), from the body's stride-averaged pose over the window's first gait period to that
        over its last."""
        x, y, yaw = self.reckoned(calibration)[-1]
        end = self._stride_pose(slice(len(self.torso) - self._stride, None))
        position = math.hypot(x - end[0], y - end[1])
        heading = abs((yaw - end[2] + math.pi) % (2 * math.pi) - math.pi)
        return float(position), float(heading)


def axis_scales(robot: Robot, gait: Gait) -> np.ndarray:
    """The largest command (3,) the step limits allow along each axis alone: vx m/s, vy m/s,
    wz rad/s. The units of command space, so that a random direction in it mixes the
    components in proportion to what the gait can do."""
    arrays = GaitArrays.of(robot, [gait])
    limits = step_limits(robot, arrays)
    return np.array([np.abs(largest_command(arrays, limits, u)[0]).max() for u in np.eye(3)])


def fitting_kinds(count: int) -> list[str]:
    """The kinds of `count` fitting trials: composite, but every `AXIS_EVERY`-th along an
    axis. The first N of a longer list are the N-trial list."""
    axes = KINDS[:3]
    return [
        axes[(index // AXIS_EVERY) % 3] if index % AXIS_EVERY == AXIS_EVERY - 1 else "composite"
        for index in range(count)
    ]


def commands(
    robot: Robot, gait: Gait, kinds: Sequence[str], rng: np.random.Generator
) -> np.ndarray:
    """One command (N, 3) per kind asked: along its direction (a random one in all three
    components for `composite`, either sign), a random share of the step limits' largest."""
    arrays = GaitArrays.of(robot, [gait])
    limits = step_limits(robot, arrays)
    scale = axis_scales(robot, gait)
    chosen = []
    for kind in kinds:
        if kind == "composite":
            direction = rng.normal(size=3) * scale
        else:
            direction = np.array(UNITS[kind], dtype=float) * rng.choice((-1.0, 1.0))
        unit = direction / np.linalg.norm(direction)
        top = largest_command(arrays, limits, tuple(unit))[0]
        chosen.append(top * rng.uniform(*SHARE))
    return np.array(chosen)


def run(
    robot: Robot,
    gait: Gait,
    kinds: Sequence[str],
    planned: np.ndarray,
    variation: Variation,
    seconds: float = 4.0,
    settle: float = 1.0,
    jobs: int = 1,
    batch: int = 16,
    progress: Callable[[int], None] | None = None,
) -> list[Trial]:
    """Walk each planned command on the robot, `batch` trials at a time (one `walk_batch`
    each), in `jobs` worker processes (1: here, on one physics thread); the trials, in order.

    Processes rather than physics threads, so that the motion engine's Python runs in
    parallel too: on a shared 2-core machine 96 trials of 5 s took at least 3.4 s in 2
    processes, 3.8 s on 2 physics threads (docs/performance.md). A script calling this with
    `jobs` > 1 needs the `if __name__ == "__main__":` guard: the workers are spawned, and
    import it."""
    planned = np.asarray(planned, dtype=float).reshape(-1, 3)
    if jobs > 1:  # every worker busy: no fewer chunks than workers
        batch = max(1, min(batch, math.ceil(len(planned) / jobs)))
    chunks = [
        (robot, gait, list(kinds[start : start + batch]), planned[start : start + batch],
         variation, seconds, settle)
        for start in range(0, len(planned), batch)
    ]  # fmt: skip
    if jobs <= 1 or len(chunks) == 1:
        done = []
        for chunk in chunks:
            done.append(_walk(*chunk))
            if progress is not None:
                progress(len(done[-1]))
        return [trial for trials in done for trial in trials]
    # Spawned, not forked: the parent may hold MuJoCo's and tqdm's threads.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(min(jobs, len(chunks)), mp_context=context) as pool:
        futures = [pool.submit(_walk, *chunk) for chunk in chunks]
        for future in as_completed(futures):
            if progress is not None:
                progress(len(future.result()))
        return [trial for future in futures for trial in future.result()]


def _walk(
    robot: Robot,
    gait: Gait,
    kinds: list[str],
    planned: np.ndarray,
    variation: Variation,
    seconds: float,
    settle: float,
) -> list[Trial]:
    """One batch of trials on one physics thread."""
    count = len(planned)
    results, recordings = walk_batch(
        robot, [gait] * count, planned, seconds, settle, [variation] * count, True, threads=1
    )
    frame = float(recordings[0].time[1] - recordings[0].time[0])
    settled = round(settle / frame)
    # The window: the longest run of whole gait periods after settling.
    periods = int((len(recordings[0].time) - 1 - settled) * frame / gait.period + 1e-9)
    length = round(periods * gait.period / frame) + 1
    return [
        Trial(
            kind,
            np.asarray(result.commanded),
            np.asarray(result.applied),
            recording.torso[settled : settled + length],
            frame,
            gait.period,
            result.fell,
        )
        for kind, result, recording in zip(kinds, results, recordings, strict=True)
    ]


def variation(robot: Robot, seed: int | None, floor_friction: float | None = None) -> Variation:
    """The robot `--variation SEED` names: its servo strengths, weight distribution and floor
    drawn from the seed (None: the nominal robot); `floor_friction` overrides the floor's."""
    if seed is None:
        return Variation(floor_friction=floor_friction)
    rng = np.random.default_rng(seed)
    friction = floor_friction if floor_friction is not None else round(rng.uniform(0.7, 1.1), 3)
    return Variation.sample(rng, robot.total_mass, floor_friction=friction)


@dataclass(frozen=True)
class Errors:
    """Odometry errors over trials: position error as a share of the distance travelled (%),
    heading error per metre travelled (°/m) and as a share of the angle turned (%)."""

    position_error_pct: float
    heading_error_deg_per_m: float
    heading_error_pct_of_turn: float
    trials: int

    def as_dict(self) -> dict[str, float]:
        return {
            "position_error_pct": round(self.position_error_pct, 3),
            "heading_error_deg_per_m": round(self.heading_error_deg_per_m, 3),
            "heading_error_pct_of_turn": round(self.heading_error_pct_of_turn, 3),
            "trials": self.trials,
        }


def errors(trials: Sequence[Trial], calibration: Calibration | Sequence[Calibration]) -> Errors:
    """Summed over the trials (so a short trial weighs as little as it travelled), each
    through `calibration` (or its own: one per trial, as cross-validation has them)."""
    own = list(calibration) if isinstance(calibration, Sequence) else [calibration] * len(trials)
    position = heading = distance = turned = 0.0
    for trial, its in zip(trials, own, strict=True):
        p, h = trial.error(its)
        position, heading = position + p, heading + h
        distance, turned = distance + trial.distance, turned + trial.turned
    return Errors(
        100 * position / max(distance, 1e-9),
        math.degrees(heading) / max(distance, 1e-9),
        100 * heading / max(turned, 1e-9),
        len(trials),
    )
