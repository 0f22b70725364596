"""Which trials teach the odometry, and how wrong is it on them? Calibration trials in simulation.

A trial walks one simulated robot at one constant command for a few seconds (after settling)
and keeps what its body did: the velocity `quadgait.measure` finds, and the torso's path.
Commands are spread over the gait's step-limit region — a random direction in (vx, vy, wz),
scaled to a random share of the largest command the step limits allow along it — so that all
three components combine. Held-out trials come in four kinds: straight (vx), sideways (vy),
turning (wz) and composite (all three), from a seed the fitting never sees.

The odometry error of a trial: start the dead reckoning at the body's true pose when the window
begins, integrate the calibrated velocity of the applied command, and compare with where the
body really is when it ends — the distance between the two, and the heading difference.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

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

    @property
    def measured(self) -> np.ndarray:
        """The body's velocity over the window (`quadgait.measure.body_velocity`): whole gait
        periods, so that the stride's sway cancels."""
        time = np.arange(len(self.torso)) * self.frame
        return np.array(body_velocity(self.torso, time))

    @property
    def distance(self) -> float:
        """The path the body travelled in the window, m."""
        return float(np.linalg.norm(np.diff(self.torso[:, :2], axis=0), axis=1).sum())

    @property
    def turned(self) -> float:
        """How far it turned in the window, rad."""
        yaw = np.unwrap(yaw_roll_pitch(self.torso[:, 3:7])[0])
        return float(abs(yaw[-1] - yaw[0]))

    def _stride_pose(self, frames: slice) -> tuple[float, float, float]:
        """The body's pose averaged over one gait period: where it is, its stride's sway aside."""
        yaw = np.unwrap(yaw_roll_pitch(self.torso[:, 3:7])[0])[frames]
        xy = self.torso[frames, :2].mean(axis=0)
        return float(xy[0]), float(xy[1]), float(yaw.mean())

    def error(self, calibration: Calibration) -> tuple[float, float]:
        """Odometry through `calibration` against the body: (position error m, heading error
        rad), from the body's stride-averaged pose over the window's first gait period to that
        over its last."""
        stride = max(1, round(self.period / self.frame))
        start = self._stride_pose(slice(0, stride))
        end = self._stride_pose(slice(len(self.torso) - stride, None))
        velocity = tuple(float(v) for v in calibration.velocity(self.applied))
        pose = start
        for _ in range(len(self.torso) - stride):
            pose = dead_reckoning(pose, velocity, self.frame)
        position = math.hypot(pose[0] - end[0], pose[1] - end[1])
        heading = abs((pose[2] - end[2] + math.pi) % (2 * math.pi) - math.pi)
        return position, heading


def commands(
    robot: Robot, gait: Gait, kinds: Sequence[str], rng: np.random.Generator
) -> np.ndarray:
    """One command (N, 3) per kind asked: along its direction (a random one in all three
    components for `composite`, either sign), a random share of the step limits' largest."""
    arrays = GaitArrays.of(robot, [gait])
    limits = step_limits(robot, arrays)
    # Axis scales: the largest command along each axis alone, so a random direction in the
    # scaled space mixes the components in proportion to what the gait can do.
    scale = np.array([np.abs(largest_command(arrays, limits, u)[0]).max() for u in np.eye(3)])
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
    threads: int = 0,
    batch: int = 16,
    progress: Callable[[int], None] | None = None,
) -> list[Trial]:
    """Walk each planned command on the robot (`batch` trials at a time); the trials."""
    trials: list[Trial] = []
    for start in range(0, len(planned), batch):
        chunk = planned[start : start + batch]
        count = len(chunk)
        results, recordings = walk_batch(
            robot, [gait] * count, chunk, seconds, settle, [variation] * count, True, threads
        )
        frame = float(recordings[0].time[1] - recordings[0].time[0])
        settled = round(settle / frame)
        # The window: the longest run of whole gait periods after settling.
        periods = int((len(recordings[0].time) - 1 - settled) * frame / gait.period + 1e-9)
        length = round(periods * gait.period / frame) + 1
        for offset, (result, recording) in enumerate(zip(results, recordings, strict=True)):
            trials.append(
                Trial(
                    kinds[start + offset],
                    np.asarray(result.commanded),
                    np.asarray(result.applied),
                    recording.torso[settled : settled + length],
                    frame,
                    gait.period,
                    result.fell,
                )
            )
        if progress is not None:
            progress(count)
    return trials


def variation(
    robot: Robot, seed: int | None, floor_friction: float | None = None
) -> Variation:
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


def errors(trials: Sequence[Trial], calibration: Calibration) -> Errors:
    """Summed over the trials (so a short trial weighs as little as it travelled)."""
    position = heading = distance = turned = 0.0
    for trial in trials:
        p, h = trial.error(calibration)
        position, heading = position + p, heading + h
        distance, turned = distance + trial.distance, turned + trial.turned
    return Errors(
        100 * position / max(distance, 1e-9),
        math.degrees(heading) / max(distance, 1e-9),
        100 * heading / max(turned, 1e-9),
        len(trials),
    )
