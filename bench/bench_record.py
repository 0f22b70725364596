"""Benchmark of MCAP recording (quadgait.record): what it costs the caller, and the file it makes.

Run:  .venv/bin/python bench/bench_record.py [--seconds 20]

* caller's cost: `Recorder.frame(...)` with a simulated walk's real arrays (every channel),
  timed on the caller's thread — back to back, and paced at the 8 ms motion frame as a
  control loop calls it (with the writer thread working in between; a cold cache after the
  pause makes the paced figure the larger);
* the same copy-and-queue with no recorder behind it, to show what is the copying itself;
* the writer thread's throughput (frames/s it encodes and writes), its headroom over 125/s;
* file size per minute of walking (a `--seconds` walk of the default gait, scaled to 60 s);
* the robot link (`quadgait robot`, its own process, walking at 0.1 m/s): frame overruns and
  frame compute time with recording off and on, in alternating `--robot-seconds` blocks of
  one run, and the robot's own file per minute (`--robot-seconds 0` skips it).

`time_frames` is for others to reuse (the robot link's loop with recording on and off).
Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait import gait as gait_module
from quadgait import record, robots
from quadgait.link import RobotClient
from quadgait.sim import run as sim_run


def time_frames(call: Callable[[int], object], frames: int, period: float | None) -> dict:
    """Call `call(index)` for index 0..frames-1, every `period` s (None: back to back); its
    cost on the caller's thread: median, 99th percentile and worst, µs."""
    took = np.empty(frames)
    deadline = time.perf_counter()
    for index in range(frames):
        started = time.perf_counter()
        call(index)
        took[index] = time.perf_counter() - started
        if period is not None:
            deadline += period
            pause = deadline - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
    micro = took * 1e6
    return {
        "median_us": float(np.median(micro)),
        "p99_us": float(np.percentile(micro, 99)),
        "max_us": float(micro.max()),
    }


def walk_frames(seconds: float):
    """A simulated walk's recording (every channel) and its robot."""
    robot = robots.load("ers210")
    gait = gait_module.resolve(robot.default_gait, robot)
    _, recording = sim_run.walk(robot, gait, (0.15, 0.0, 0.0), seconds, 1.0, record=True)
    return robot, recording


def frame_call(recorder: record.Recorder, recording) -> Callable[[int], object]:
    """`recorder.frame(...)` with row `index` of a recording, as a control loop would."""
    rows = len(recording.time)

    def call(index: int) -> object:
        row = index % rows
        return recorder.frame(
            index * 0.008,
            recording.joints[row],
            recording.targets[row],
            speeds=recording.speeds[row],
            torques=recording.torques[row],
            torso=recording.torso[row],
            odometry=(0.0, 0.0, 0.0),
            paws=recording.paws[row],
            contacts=recording.contacts[row],
            commanded=recording.commanded[row],
            applied=recording.applied[row],
            scale=float(recording.scale[row]),
            index=index,
            compute=1e-4,
        )

    return call


def copy_only(recording) -> Callable[[int], object]:
    """The caller's share of `frame`, without a recorder: the copies and a deque append."""
    from collections import deque

    queue: deque = deque(maxlen=1000)
    rows = len(recording.time)

    def call(index: int) -> None:
        row = index % rows
        arrays = (
            recording.joints[row],
            recording.targets[row],
            recording.speeds[row],
            recording.torques[row],
            recording.torso[row],
            (0.0, 0.0, 0.0),
            recording.paws[row],
            recording.contacts[row],
            recording.commanded[row],
            recording.applied[row],
        )
        queue.append(tuple(np.array(a, dtype=float) for a in arrays))

    return call


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="walk to record (20 s)")
    parser.add_argument(
        "--robot-seconds", type=float, default=30.0, help="each robot block, off and on (30 s)"
    )
    arguments = parser.parse_args()
    robot, recording = walk_frames(arguments.seconds)
    folder = Path(tempfile.mkdtemp())
    settings = {"robot": robot.name, "frame": 0.008}
    frames = len(recording.time)

    with record.Recorder(folder / "hot.mcap", robot.joint_names, settings) as recorder:
        hot = time_frames(frame_call(recorder, recording), 2000, None)
        hot["dropped"] = recorder.dropped
    with record.Recorder(folder / "paced.mcap", robot.joint_names, settings) as recorder:
        paced = time_frames(frame_call(recorder, recording), 1250, 0.008)
        paced["dropped"] = recorder.dropped
    bare_hot = time_frames(copy_only(recording), 2000, None)
    bare_paced = time_frames(copy_only(recording), 1250, 0.008)

    path = folder / "walk.mcap"
    started = time.perf_counter()
    recording.save_mcap(path, robot.joint_names)
    written = time.perf_counter() - started
    size = os.path.getsize(path)
    seconds = recording.time[-1]
    started = time.perf_counter()
    record.read(path)
    read = time.perf_counter() - started

    print(f"Recorder.frame on the caller's thread, every channel ({frames} walk frames reused):")
    print(f"  back to back:       {_line(hot)}")
    print(f"  paced at 8 ms:      {_line(paced)}")
    print(f"  copies alone, b2b:  {_line(bare_hot)}")
    print(f"  copies alone, 8 ms: {_line(bare_paced)}")
    print(
        f"writer thread: {frames / written:.0f} frames/s ({frames} frames in {written:.2f} s; "
        f"the loop makes 125/s)"
    )
    print(
        f"file: {size / 1e6:.2f} MB for {seconds:.1f} s of walking = "
        f"{size / seconds * 60 / 1e6:.1f} MB per minute ({size / frames:.0f} B per frame)"
    )
    print(f"read back: {read:.2f} s ({frames / read:.0f} frames/s)")
    if arguments.robot_seconds > 0:
        robot_blocks(arguments.robot_seconds, folder)


def robot_blocks(seconds: float, folder: Path) -> None:
    """The robot link with recording off, on, off, on: overruns and compute per block."""
    executable = Path(sys.executable).with_name("quadgait")
    process = subprocess.Popen(
        [str(executable), "robot", "--port", "0", "--recordings-dir", str(folder / "robot")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    blocks = []
    try:
        port = int(re.search(r":(\d+)$", process.stdout.readline().strip()).group(1))
        with RobotClient(port=port) as client:
            client.set_command(vx=0.1)
            time.sleep(2.0)
            for index, recording in enumerate((False, True, False, True)):
                if recording:
                    client.start_recording(f"block-{index}")
                before = client.get_state()["timing"]
                time.sleep(seconds)
                after = client.get_state()["timing"]
                summary = client.stop_recording()["recording"] if recording else None
                frames = after["frames"] - before["frames"]
                compute = (
                    after["compute_mean_s"] * after["frames"]
                    - before["compute_mean_s"] * before["frames"]
                ) / max(frames, 1)
                blocks.append(
                    (recording, after["overruns"] - before["overruns"], frames, compute, summary)
                )
    finally:
        process.terminate()
        process.wait(10)
    print(f"robot link, {seconds:g} s blocks (quadgait robot, 0.1 m/s):")
    for recording, late, frames, compute, summary in blocks:
        line = (
            f"  recording {'on ' if recording else 'off'}: {late} overruns in {frames} frames, "
            f"frame compute mean {compute * 1e3:.3f} ms"
        )
        if summary is not None:
            size = os.path.getsize(summary["path"])
            line += (
                f"; {summary['frames']} frames written, {summary['dropped']} dropped, "
                f"{size / 1e6:.2f} MB = {size / (summary['frames'] * 0.008) * 60 / 1e6:.1f} "
                "MB per minute"
            )
        print(line)


def _line(figures: dict) -> str:
    dropped = f", dropped {figures['dropped']}" if "dropped" in figures else ""
    return (
        f"median {figures['median_us']:.1f} µs, p99 {figures['p99_us']:.1f} µs, "
        f"max {figures['max_us']:.0f} µs{dropped}"
    )


if __name__ == "__main__":
    main()
