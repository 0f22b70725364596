"""A short recording with a gait change, for the studio's replay tests: a trot, then a pace.

Two simulated walks (`quadgait.sim.run.walk`) written one after the other with `Recorder`, the
second moved on in time and along the floor to start where the first ended, and a gait change
between them (signed "test").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from quadgait import gait as gait_module
from quadgait import robots
from quadgait.record import Recorder
from quadgait.sim import run as sim_run

SECONDS = 1.5
"""Each walk's length, s: the pace starts at about this time."""


def trot_then_pace(path: Path) -> float:
    """Write the recording to `path`; returns the time of the gait change, s."""
    robot = robots.load("ers210")
    trot, pace = (gait_module.resolve(name, robot) for name in ("trot", "pace"))
    _, first = sim_run.walk(robot, trot, (0.1, 0.0, 0.0), SECONDS, settle=0.5, record=True)
    _, second = sim_run.walk(robot, pace, (0.05, 0.0, 0.3), SECONDS, settle=0.5, record=True)
    frame = first.frame
    change = float(first.time[-1] + frame)
    shift = first.torso[-1, :2] - second.torso[0, :2]
    recorder = Recorder(path, robot.joint_names, first.settings("test"), blocking=True)
    recorder.gait(0.0, trot, "test")
    index = 0
    for part, start in ((first, 0.0), (second, change)):
        if part is second:
            recorder.gait(change, pace, "test")
        for row, at in enumerate(part.time.tolist()):
            torso = part.torso[row].copy()
            torso[:2] += shift if part is second else 0.0
            recorder.frame(
                start + at - part.time[0],
                part.joints[row],
                part.targets[row],
                speeds=part.speeds[row],
                torques=part.torques[row],
                torso=torso,
                odometry=np.array([torso[0], torso[1], 0.0]),
                paws=part.paws[row],
                contacts=part.contacts[row],
                commanded=part.commanded[row],
                applied=part.applied[row],
                scale=float(part.scale[row]),
                index=index,
            )
            index += 1
    summary = recorder.close()
    assert summary.error is None, summary.error
    return change
