"""Benchmark of the robot link: gait-change latency, frame overruns, server memory.

Run:  .venv/bin/python bench/bench_link.py [--changes 1000] [--seconds 60] [--isolated 100]

Starts `quadgait robot` (the simulated ERS-210) as its own process on a loopback port, then:
* latency: `set_gait` sent -> its reply, `--changes` times, each sent right after the previous
  reply. The robot handles a request between frames as soon as it arrives and replies when the
  change is *committed*, before the frame that uses it starts (docs/protocol.md). That frame
  starts `frame_starts_in_s` later (the reply says, measured on the robot: the frame's deadline
  minus the moment of the commit), plus its start lag (how late after its deadline a frame
  starts, `start_lag_*` of the robot's timing). So "sent -> start of the frame using it" is at
  most reply latency + `frame_starts_in_s` (the reply's trip back is in both), reported as
  `to_frame_start`, and the start lag on top is reported for the same frames.
  Changes this fast supersede each other before the robot computes each gait's own step limits
  (it waits 16 ms of quiet for that, `link.robot.REFINE_AFTER`): the `isolated` figures are
  `--isolated` changes 100 ms apart, each followed by that 45 ms computation in the background.
* overruns: 10 clients subscribed to telemetry at 60 Hz for `--seconds`, the robot's own count
  of late frames;
* memory: the robot process's resident set size sampled every second over that time.
Targets (issues 4, 13): latency p99 <= 8 ms; overruns < 0.1% of frames; memory flat.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from quadgait.link import RobotClient


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=1000)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--isolated", type=int, default=100)
    arguments = parser.parse_args()
    executable = Path(sys.executable).with_name("quadgait")
    robot = subprocess.Popen(
        [str(executable), "robot", "--port", "0", "--gaits-dir", "/tmp/quadgait-bench-gaits"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        line = robot.stdout.readline()
        port = int(re.search(r":(\d+)$", line.strip()).group(1))
        with RobotClient(port=port) as client:
            client.set_command(vx=0.1)
            latencies, starts_in = [], []
            for index in range(arguments.changes):
                started = time.perf_counter()
                result = client.set_gait(beta=0.40 if index % 2 else 0.42)
                latencies.append(time.perf_counter() - started)
                starts_in.append(result["frame_starts_in_s"])
            during_changes = client.get_state()["timing"]
            isolated = []
            for index in range(arguments.isolated):
                time.sleep(0.1)
                started = time.perf_counter()
                client.set_gait(beta=0.40 if index % 2 else 0.42)
                isolated.append(time.perf_counter() - started)
            before = client.get_state()["timing"]

            stop = threading.Event()
            subscribers = [RobotClient(port=port) for _ in range(10)]
            received = [0] * 10

            def drain(number: int, subscriber: RobotClient) -> None:
                subscriber.subscribe(60)
                while not stop.is_set():
                    for _ in subscriber.telemetry(limit=60, timeout=1):
                        received[number] += 1

            threads = [
                threading.Thread(target=drain, args=(n, s), daemon=True)
                for n, s in enumerate(subscribers)
            ]
            for thread in threads:
                thread.start()
            memory = []
            started = time.time()
            while time.time() - started < arguments.seconds:
                memory.append((round(time.time() - started), rss_kib(robot.pid)))
                client.get_state()  # also keeps this connection from being closed as idle
                time.sleep(1.0)
            stop.set()
            after = client.get_state()["timing"]
            for subscriber in subscribers:
                subscriber.close()
    finally:
        robot.terminate()
        robot.wait(5)

    frames = after["frames"] - before["frames"]
    overruns = after["overruns"] - before["overruns"]
    latency = np.array(latencies) * 1000
    to_start = latency + np.array(starts_in) * 1000
    alone = np.array(isolated) * 1000 if isolated else np.zeros(1)
    results = {
        "set_gait_latency_p50_ms": float(np.percentile(latency, 50)),
        "set_gait_latency_p99_ms": float(np.percentile(latency, 99)),
        "set_gait_latency_max_ms": float(latency.max()),
        "set_gait_to_frame_start_p50_ms": float(np.percentile(to_start, 50)),
        "set_gait_to_frame_start_p99_ms": float(np.percentile(to_start, 99)),
        "frame_start_lag_mean_ms": 1000 * during_changes["start_lag_mean_s"],
        "frame_start_lag_max_ms": 1000 * during_changes["start_lag_max_s"],
        "set_gait_isolated_p50_ms": float(np.percentile(alone, 50)),
        "set_gait_isolated_p99_ms": float(np.percentile(alone, 99)),
        "frames_with_10_subscribers": frames,
        "overruns": overruns,
        "overrun_percent": 100.0 * overruns / max(frames, 1),
        "telemetry_received_per_client_hz": float(np.mean(received) / arguments.seconds),
        "rss_first_kib": memory[0][1],
        "rss_last_kib": memory[-1][1],
        "rss_max_kib": max(m for _, m in memory),
    }
    machine = platform.processor() or platform.machine()
    print(f"quadgait link benchmark, {datetime.date.today()}, {machine}")
    for key, value in results.items():
        print(f"{key:36s} {value:12.3f}")
    print("rss over time (s, KiB):", memory[:: max(1, len(memory) // 12)])
    print(json.dumps(results))


if __name__ == "__main__":
    main()
