"""Benchmark: the control loop while the robot does its costly work on a loaded machine.

Run:  .venv/bin/python bench/bench_background.py [--rounds 4] [--busy 3] [--json PATH]

The robot computes some things off its 8 ms loop: whether each gait it keeps can be walked
(`list_gaits`, tens of ms a gait, what a studio asks when it connects) and a new gait's own
step limits (45 ms). Two ways of running that work are compared in one run, on the same
machine:

* `thread`: in niced threads of the robot's process (how it ran before 2026-12-23);
* `process`: in the robot's worker process (`quadgait.link.background`, how it runs now).

For each, a simulated ERS-210 `Controller` with its server runs in this process, its control
loop and link thread at SCHED_FIFO where allowed (as `quadgait robot` runs them), `--busy`
processes spin on the CPUs, and a client asks `--rounds` times for `list_gaits` (the verdicts
forgotten before each) and changes the gait (then waits for its own step limits). Reported over
that window: frames that started more than a frame late (overruns), the largest frame compute
time and start lag, and how long the work took. A real robot's servo watchdog fires after
100 ms without a frame (issue 22).
"""

from __future__ import annotations

import argparse
import asyncio
import datetime
import json
import platform
import subprocess
import sys
import threading
import time
from pathlib import Path

from quadgait import gait, robots, scheduling
from quadgait.link import RobotClient
from quadgait.link.robot import Controller, FrameTiming
from quadgait.link.server import RobotServer
from quadgait.sim.backend import SimulatedBackend

ERS210 = robots.load("ers210")


def _inline(function, *arguments):
    return function(*arguments)


def measure(mode: str, rounds: int, busy: int, gaits_dir) -> dict:
    controller = Controller(
        ERS210, gait.preset("trot"), SimulatedBackend(ERS210), gait_store=gaits_dir, priority=True
    )
    if mode == "thread":  # the work in the calling (niced) threads, as before
        controller.background.run = _inline
        controller.gaits._run = _inline
    else:
        controller.background.start()
        controller.background.run(time.sleep, 0.0)  # started and imported before the window
    server = RobotServer(controller, "127.0.0.1", 0)
    loop = asyncio.new_event_loop()
    link = threading.Thread(target=loop.run_forever, daemon=True)
    link.start()
    loop.call_soon_threadsafe(scheduling.raise_priority, "the link")
    port = asyncio.run_coroutine_threadsafe(server.start(), loop).result(60)
    controller.start()
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    try:
        with RobotClient("127.0.0.1", port, name="bench", timeout=120) as client:
            time.sleep(1.0)
            controller.timing = FrameTiming()
            started = time.monotonic()
            listing = changes = 0.0
            for round_ in range(rounds):
                controller.gaits._verdicts.clear()
                at = time.monotonic()
                client.list_gaits()
                listing += time.monotonic() - at
                at = time.monotonic()
                client.set_gait(period=0.6 + 0.02 * (round_ % 5))
                while not client.get_step_limits()["final"]:
                    time.sleep(0.01)
                changes += time.monotonic() - at
            window = time.monotonic() - started
            timing = controller.timing.as_dict()
    finally:
        for spinner in spinners:
            spinner.kill()
        asyncio.run_coroutine_threadsafe(server.close(), loop).result(60)
        loop.call_soon_threadsafe(loop.stop)
        link.join(60)
        controller.stop()
    return {
        "mode": mode,
        "window_s": round(window, 2),
        "frames": timing["frames"],
        "overruns": timing["overruns"],
        "compute_max_ms": round(1000 * timing["compute_max_s"], 1),
        "start_lag_max_ms": round(1000 * timing["start_lag_max_s"], 1),
        "list_gaits_mean_s": round(listing / rounds, 3),
        "gait_change_to_final_mean_s": round(changes / rounds, 3),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--busy", type=int, default=3, help="CPU-spinning processes beside it")
    parser.add_argument("--json", help="write the results here too")
    arguments = parser.parse_args()
    import tempfile

    results = []
    for mode in ("thread", "process", "thread", "process"):
        with tempfile.TemporaryDirectory() as gaits_dir:
            result = measure(mode, arguments.rounds, arguments.busy, Path(gaits_dir))
        print(json.dumps(result), flush=True)
        results.append(result)
    report = {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": f"{platform.node()} ({platform.processor() or platform.machine()}, "
        f"{__import__('os').cpu_count()} CPUs)",
        "command": "bench/bench_background.py " + " ".join(sys.argv[1:]),
        "busy": arguments.busy,
        "rounds": arguments.rounds,
        "results": results,
    }
    if arguments.json:
        with open(arguments.json, "w") as file:
            json.dump(report, file, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
