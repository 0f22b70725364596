"""Benchmark of the robot link: gait-change latency, frame overruns, server memory.

Run:  .venv/bin/python bench/bench_link.py [--changes 1000] [--seconds 60] [--isolated 100]
                                             [--soak-seconds 10] [--soak-clients 5]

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
* memory: the robot process's resident set size sampled every second over that time;
* soak: 100 connections at once (each asks one state), then `--soak-clients` clients each
  subscribed at 60 Hz and sending set_command + get_state as fast as replies come, for
  `--soak-seconds`: the robot's frames and overruns under that load, and the requests served
  (what `tests/test_link.py`'s soak test asserted as overruns <= 5% of frames until issue 20:
  the test now checks the behaviour, the loop running on and nobody refused, and this measures).
Targets (issues 4, 13): latency p99 <= 8 ms; overruns < 0.1% of frames; memory flat;
under the soak, overruns <= 5% of frames.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import re
import socket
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
    parser.add_argument("--soak-seconds", type=float, default=10.0)
    parser.add_argument("--soak-clients", type=int, default=5)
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
            soak = soak_run(port, client, arguments.soak_seconds, arguments.soak_clients)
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
        **soak,
    }
    machine = platform.processor() or platform.machine()
    print(f"quadgait link benchmark, {datetime.date.today()}, {machine}")
    for key, value in results.items():
        print(f"{key:36s} {value:12.3f}")
    print("rss over time (s, KiB):", memory[:: max(1, len(memory) // 12)])
    print(json.dumps(results))


def first_line(connection: socket.socket) -> bytes:
    data = b""
    while b"\n" not in data and (chunk := connection.recv(65536)):
        data += chunk
    return data.split(b"\n", 1)[0]


def soak_run(port: int, monitor: RobotClient, seconds: float, count: int) -> dict[str, float]:
    """100 connections at once, then `count` clients hammering for `seconds`: the robot's
    frames and overruns meanwhile, and the request pairs served."""
    connections = [socket.create_connection(("127.0.0.1", port), timeout=60) for _ in range(100)]
    for connection in connections:
        connection.sendall(b'{"type": "get_state", "id": 1}\n')
    answered_at_once = sum(json.loads(first_line(connection))["ok"] for connection in connections)
    for connection in connections:
        connection.close()
    before = monitor.get_state()["timing"]
    served = [0] * count
    stop = threading.Event()

    def hammer(number: int) -> None:
        rng = np.random.default_rng(number)
        with RobotClient(port=port, timeout=60) as hammering:
            hammering.subscribe(60)
            while not stop.is_set():
                hammering.set_command(*rng.uniform(-0.3, 0.3, 3))
                hammering.get_state()
                served[number] += 1

    threads = [threading.Thread(target=hammer, args=(n,), daemon=True) for n in range(count)]
    for thread in threads:
        thread.start()
    time.sleep(seconds)
    stop.set()
    for thread in threads:
        thread.join(60)
    after = monitor.get_state()["timing"]
    frames = after["frames"] - before["frames"]
    overruns = after["overruns"] - before["overruns"]
    return {
        "soak_connections_answered_of_100": answered_at_once,
        "soak_frames": frames,
        "soak_frames_per_s": frames / seconds,
        "soak_overruns": overruns,
        "soak_overrun_percent": 100.0 * overruns / max(frames, 1),
        "soak_request_pairs_per_s": sum(served) / seconds,
    }


if __name__ == "__main__":
    main()
