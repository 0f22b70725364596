"""How does a gait really walk? Runs of the simulated robot, measured on its body.

`walk_batch` runs N simulated robots at once (`quadgait.sim.body`) — each its own gait,
command and `Variation` — with the batched motion engine computing every robot's frame in one
call. `walk` is one such run, `walk_robust` one command under every condition of the robust set
(`quadgait.sim.conditions`: time steps, frictions, uneven floors, servo variations).
`replay` re-simulates a recording's joint targets (`quadgait replay --physics`).
What is measured, and how, is `quadgait.measure`: the torso's velocity in its heading frame,
tilt, falls, slip, sinking, swing contact, joint speeds and torques at every physics step.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence

import numpy as np

from quadgait import measure, stopping
from quadgait.engine import BatchEngine
from quadgait.gait import Gait
from quadgait.measure import WalkResult
from quadgait.robots import Robot
from quadgait.sim.body import SimulatedBodies
from quadgait.sim.conditions import ROBUST_CONDITIONS, floor_seed
from quadgait.sim.model import Variation
from quadgait.sim.recording import Recording


def walk(
    robot: Robot,
    gait: Gait,
    command: Sequence[float] = (0.0, 0.0, 0.0),
    seconds: float = 5.0,
    settle: float = 1.0,
    variation: Variation | None = None,
    record: bool = False,
    should_stop: Callable[[], bool] = stopping.requested,
) -> tuple[WalkResult, Recording | None]:
    """Run one simulated robot; return what was measured (and the recording if asked)."""
    results, recordings = walk_batch(
        robot,
        [gait],
        [command],
        seconds,
        settle,
        [variation or Variation()],
        record,
        should_stop=should_stop,
    )
    return results[0], (recordings[0] if recordings else None)


def walk_batch(
    robot: Robot,
    gaits: Sequence[Gait],
    commands: Sequence[Sequence[float]],
    seconds: float = 5.0,
    settle: float = 1.0,
    variations: Sequence[Variation] | None = None,
    record: bool = False,
    threads: int = 0,
    should_stop: Callable[[], bool] = stopping.requested,
) -> tuple[list[WalkResult], list[Recording]]:
    """Run N simulated robots at once; N results (and recordings), identical to N single runs.

    `threads`: the physics thread pool's size (0: all CPUs). The command ramps up over the
    first half of the settling time; measurements cover the time after settling.
    `should_stop` is asked every motion frame (by default: whether the command running this
    was asked to stop, `quadgait.stopping`); when it says yes the run is dropped and
    `stopping.Stopped` raised.
    """
    count = len(gaits)
    variations = list(variations) if variations is not None else [Variation()] * count
    commands = np.asarray(commands, dtype=float).reshape(count, 3)
    if len(variations) != count:
        raise ValueError(f"need {count} variations, got {len(variations)}")
    if not 0 <= settle < seconds:
        raise ValueError(f"settle ({settle}) must lie in [0, seconds = {seconds})")
    variations = [
        _laid(v, command, seconds) for v, command in zip(variations, commands, strict=True)
    ]
    engine = BatchEngine(robot, gaits)
    frame = engine.frame
    bodies = SimulatedBodies(robot, variations, frame, threads)
    bodies.stand(engine.targets)

    frames = round(seconds / frame)
    settle_frames = round(settle / frame)
    ramp_frames = max(1, settle_frames // 2)
    samples = _PhysicsSamples(bodies, frames, settle_frames)
    log = _FrameLog(bodies, frames, full=record)
    log.take(0, engine.targets)
    log.take_engine(0, np.zeros_like(commands), engine, 0.0)
    # Which legs swing, as the servos act: the engine's flags of `latency` frames before
    # (before the first frames, the standing pose: every leg in stance).
    latency = bodies.pipeline.latencies
    stance = np.ones((frames + int(latency.max(initial=0)), count, 4), dtype=bool)
    rows = np.arange(count)
    for index in range(frames):
        if should_stop():
            raise stopping.Stopped(f"stopped at frame {index} of {frames}")
        started = time.perf_counter()
        ramp = min(1.0, (index + 1) / ramp_frames)
        commanded = commands * ramp
        targets = engine.step(commanded)
        bodies.write(targets)
        samples.frame = index
        bodies.step(samples.record)
        stance[index + latency, rows] = engine.stance
        samples.record_swing(index, ~stance[index])
        log.take(index + 1, targets)
        log.take_engine(index + 1, commanded, engine, time.perf_counter() - started)

    loaded = log.touch > measure.load_threshold(robot)
    contact = measure.contact_threshold(robot)
    swing_load = measure.swing_load_threshold(robot)
    results = []
    for row, variation in enumerate(variations):
        trace = measure.Trace(
            log.torso[:, row],
            log.paws[:, row],
            loaded[:, row],
            samples.speeds(row),
            samples.torques(row),
            samples.swing_contact(row, contact),
            settle_frames,
            samples.swing_contact(row, swing_load),
        )
        run = (commands[row], engine.command[row], bodies.stand_height[row])
        conditions = _conditions(robot, variation, run, (frame, seconds, settle))
        results.append(measure.summarise(trace, conditions))
    if not record:
        return results, []
    return results, log.recordings(gaits, variations, loaded)


class _FrameLog:
    """Each motion frame's torso poses, joints, targets, paws' lowest points and touch
    readings of a batch run, (frames + 1, N, ...); with `full` (a recorded run) also the
    joint speeds and torques (the frame's last physics-step sample), the commanded and
    applied walk commands, their scale, and the frame's compute time."""

    def __init__(self, bodies: SimulatedBodies, frames: int, full: bool = False) -> None:
        self.bodies = bodies
        self.full = full
        count = bodies.count
        self.paw_bottom = np.array([0.0, 0.0, bodies.robot.paw_radius])
        self.torso = np.empty((frames + 1, count, 7))
        self.joints = np.empty((frames + 1, count, 12))
        self.targets = np.empty((frames + 1, count, 12))
        self.paws = np.empty((frames + 1, count, 4, 3))
        self.touch = np.zeros((frames + 1, count, 4))
        if full:
            self.speeds = np.empty((frames + 1, count, 12))
            self.torques = np.empty((frames + 1, count, 12))
            self.commanded = np.empty((frames + 1, count, 3))
            self.applied = np.empty((frames + 1, count, 3))
            self.scale = np.empty((frames + 1, count))
            self.compute = np.empty(frames + 1)

    def recordings(
        self, gaits: Sequence[Gait], variations: Sequence[Variation], loaded: np.ndarray
    ) -> list[Recording]:
        robot, frame = self.bodies.robot, self.bodies.frame
        times = np.arange(len(self.torso)) * frame
        return [
            Recording(
                times,
                self.torso[:, row],
                self.joints[:, row],
                self.targets[:, row],
                variation.timestep,
                variation.floor_friction or robot.paw_friction,
                speeds=self.speeds[:, row],
                torques=self.torques[:, row],
                paws=self.paws[:, row],
                contacts=loaded[:, row],
                commanded=self.commanded[:, row],
                applied=self.applied[:, row],
                scale=self.scale[:, row],
                compute=self.compute,
                robot=robot.name,
                frame=frame,
                gait=gaits[row],
                variation=variation,
            )
            for row, variation in enumerate(variations)
        ]

    def take(self, index: int, targets: np.ndarray) -> None:
        bodies = self.bodies
        self.torso[index], self.joints[index] = bodies.torso, bodies.joints
        self.targets[index] = targets
        self.paws[index] = bodies.paws - self.paw_bottom
        if index > 0:  # at the start the sensors have not been read (as the old log: zeros)
            self.touch[index] = bodies.touch[:, :4]

    def take_engine(
        self, index: int, commanded: np.ndarray, engine: BatchEngine, compute: float
    ) -> None:
        if not self.full:
            return
        bodies = self.bodies
        self.speeds[index], self.torques[index] = bodies.joint_speeds, bodies.joint_torques
        self.commanded[index], self.applied[index] = commanded, engine.command
        self.scale[index] = engine.scale
        self.compute[index] = compute


def _conditions(
    robot: Robot, variation: Variation, run: tuple[np.ndarray, np.ndarray, float], times: tuple
) -> measure.Conditions:
    """What one robot's figures are measured against: its (commanded, applied, standing
    height), its joint limits as varied, and the (frame, seconds, settle) times."""
    commanded, applied, height = run
    frame, seconds, settle = times
    return measure.Conditions(
        commanded=np.asarray(commanded, dtype=float),
        applied=np.asarray(applied, dtype=float),
        height=float(height),
        speed_limits=robot.joint_array("max_speed").reshape(12),
        no_load_speeds=robot.joint_array("no_load_speed").reshape(12)
        * variation.no_load_speed_scale,
        torque_limits=robot.joint_array("max_torque").reshape(12) * variation.strengths(),
        frame=frame,
        seconds=seconds,
        settle=settle,
        timestep=variation.timestep,
        floor_friction=variation.floor_friction or robot.paw_friction,
    )


class _PhysicsSamples:
    """Joint speeds, joint torques and swing contacts at every physics step of a batch run.

    Robots of one physics time step form a group (`SimulatedBodies.groups`); `record` is the
    bodies' per-step callback and keeps what each step left, `record_swing` which legs the
    engine swung in the frame.
    """

    def __init__(self, bodies: SimulatedBodies, frames: int, settle_frames: int) -> None:
        self.bodies = bodies
        self.settle = settle_frames
        self.frame = 0  # the motion frame being stepped
        self.groups = bodies.groups
        self.where = {}  # robot row -> (group size k, column in the group)
        self._speed, self._torque, self._contact, self._swing = {}, {}, {}, {}
        for k, ids in self.groups.items():
            n = len(ids)
            self._speed[k] = np.empty((frames, k, n, 12), dtype=np.float32)
            self._torque[k] = np.empty((frames, k, n, 12), dtype=np.float32)
            self._contact[k] = np.zeros((frames, k, n, 4), dtype=np.float32)
            self._swing[k] = np.zeros((frames, n, 4), dtype=bool)
            for column, row in enumerate(ids):
                self.where[int(row)] = (k, column)

    def record(self, substep: int, group: int, ids: np.ndarray) -> None:
        """What physics step `substep` of the current frame left for the robots of `group`."""
        bodies, frame = self.bodies, self.frame
        self._speed[group][frame, substep] = bodies.joint_speeds[ids]
        self._torque[group][frame, substep] = bodies.joint_torques[ids]
        self._contact[group][frame, substep] = bodies.touch[ids, :4]

    def record_swing(self, frame: int, swinging: np.ndarray) -> None:
        """(N, 4) which legs the engine swings this frame."""
        for k, ids in self.groups.items():
            self._swing[k][frame] = swinging[ids]

    def _column(self, table: dict, row: int) -> np.ndarray:
        k, column = self.where[row]
        return table[k][self.settle :, :, column]

    def speeds(self, row: int) -> np.ndarray:
        """(samples, 12) joint speeds after settling, rad/s."""
        return self._column(self._speed, row).reshape(-1, 12)

    def torques(self, row: int) -> np.ndarray:
        """(samples, 12) torques at the joints after settling, N·m."""
        return self._column(self._torque, row).reshape(-1, 12)

    def swing_contact(self, row: int, threshold: float) -> float:
        """Share of swing samples (leg × physics step) whose paw touches the floor."""
        k, column = self.where[row]
        swing = self._swing[k][self.settle :, column]  # (frames, 4)
        touching = self._contact[k][self.settle :, :, column] > threshold  # (frames, k, 4)
        swing_samples = swing.sum() * k
        if swing_samples == 0:
            return 0.0
        return float((touching & swing[:, None, :]).sum() / swing_samples)


def replay(
    robot: Robot,
    targets: np.ndarray,
    variation: Variation | None = None,
    frame: float | None = None,
) -> np.ndarray:
    """Re-simulate recorded joint targets (T, 12) rad, one row per motion frame: stand in the
    first row's pose, as `walk_batch` does, then write each next row and step one frame. The
    torso's path (T, 7: x y z, quaternion w x y z), as a run records it."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 12)
    bodies = SimulatedBodies(robot, [variation or Variation()], frame, threads=1)
    bodies.stand(targets[:1])
    torso = np.empty((len(targets), 7))
    torso[0] = bodies.torso[0]
    for index in range(1, len(targets)):
        bodies.write(targets[index : index + 1])
        bodies.step()
        torso[index] = bodies.torso[0]
    return torso


PATH_SPARE = 1.25
"""A body may outwalk its command: the floor is laid for this much more than command × time."""


def _laid(variation: Variation, command: np.ndarray, seconds: float) -> Variation:
    """`variation` with its uneven floor laid for the run: far enough, `PATH_SPARE` × the
    commanded speed × the run's time from the origin (`Floor.covering`); and, for a run that
    walks but whose path stays within the flat spot at the origin (turning in place, a creep),
    without that spot, so that its steps meet the floor's edges as a walk away does (turning
    in place never left the spot: the ERS-210's turning was judged on flat ground, 2.34 rad/s
    against 1.84-2.07 on the floors themselves; docs/performance.md, issue 19). A zero
    command keeps the spot: the robot stands still where it stood up."""
    floor = variation.floor
    if floor is None:
        return variation
    distance = PATH_SPARE * float(np.hypot(command[0], command[1])) * seconds
    floor = floor.covering(distance)
    if np.any(command != 0.0) and distance < floor.flat_radius:
        floor = dataclasses.replace(floor, flat_radius=0.0)
    return dataclasses.replace(variation, floor=floor)


def walk_robust(
    robot: Robot,
    gait: Gait,
    command: Sequence[float],
    seconds: float = 5.0,
    settle: float = 1.0,
    variation: Variation | None = None,
    seed: int = 0,
    threads: int = 0,
) -> tuple[WalkResult, list[WalkResult]]:
    """The same walk under every `ROBUST_CONDITIONS` condition (its uneven floors drawn from
    `seed`), in one batch; (worst, all)."""
    base = variation or Variation()
    count = len(ROBUST_CONDITIONS)
    variations = [
        condition.variation(robot, base, floor_seed(seed, 0, count, number))
        for number, condition in enumerate(ROBUST_CONDITIONS)
    ]
    results, _ = walk_batch(
        robot, [gait] * count, [command] * count, seconds, settle, variations, threads=threads
    )
    return measure.worst(results, command), results
