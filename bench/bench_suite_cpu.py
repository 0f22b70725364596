"""Benchmark: where a test suite's CPU time goes, by kind of process.

Run:  .venv/bin/python bench/bench_suite_cpu.py [--every 2] [--json F] -- [pytest arguments]

Runs `python -m pytest` with the arguments after `--` and, every `--every` seconds while it
runs, reads each process's CPU time from /proc. Each process is put in one kind by its command
line when first seen (Chromium's GPU process, its pages, the rest of Chromium; Playwright's
driver; pytest's controller and its xdist workers; the simulated robots; the tuner's and
calibrator's spawned workers; other quadgait commands; PostgreSQL; the rest), and counted
from the first reading to its last, so a process that ends between two readings loses at most
`--every` seconds of CPU. Also prints how busy the whole machine was (/proc/stat) and the
run's wall time. Processes running before the suite count only for the CPU they use during it.
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import os
import platform
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

TICKS = os.sysconf("SC_CLK_TCK")


def kind(command: bytes) -> str:
    """The kind of process a command line (its NULs as spaces) belongs to."""
    head = command[:200]
    if b"chrom" in head:
        if b"--type=gpu-process" in command:
            return "Chromium GPU process"
        if b"--type=renderer" in command:
            return "Chromium pages"
        return "Chromium, the rest"
    if b"postgres" in command[:100]:
        return "PostgreSQL"
    if b"node" in command[:60] or b"playwright" in head:
        return "Playwright driver"
    if b"exec(eval(sys.stdin.readline()))" in command:  # how execnet starts xdist's workers
        return "pytest's workers (the tests, the studios, in-process simulations)"
    if b"-m pytest" in head:
        return "pytest's controller"
    if b"quadgait robot" in command:
        return "simulated robots (quadgait robot)"
    if b"multiprocessing" in command:
        return "spawned workers (tuner, calibrator)"
    if b"quadgait" in command:
        return "other quadgait commands"
    return "the rest"


def machine_ticks() -> tuple[int, int]:
    """(busy, idle) clock ticks of all CPUs so far."""
    fields = [int(value) for value in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    idle = fields[3] + fields[4]  # idle, iowait
    return sum(fields) - idle, idle


def processes() -> Iterator[tuple[tuple[str, str], bytes, float]]:
    """Every process now: (its pid and start time, which name one process; its command line, NULs
    as spaces; its CPU seconds so far, user and system)."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # ended meanwhile
            continue
        yield (pid, fields[19]), command, (int(fields[11]) + int(fields[12])) / TICKS


class Sampler:
    """Reads every process's CPU time every `every` s until stopped; `used()` by kind."""

    def __init__(self, every: float) -> None:
        self.every = every
        self._first: dict[tuple[str, str], float] = {}
        self._last: dict[tuple[str, str], tuple[str, float]] = {}
        self._stop = threading.Event()
        self._read(first=True)
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _read(self, first: bool = False) -> None:
        for key, command, cpu in processes():
            if int(key[0]) == os.getpid():
                continue
            if first:
                self._first[key] = cpu
            seen = self._last.get(key)
            self._last[key] = (seen[0] if seen else kind(command), cpu)

    def _run(self) -> None:
        while not self._stop.wait(self.every):
            self._read()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()
        self._read()

    def used(self) -> dict[str, float]:
        totals: dict[str, float] = collections.defaultdict(float)
        for key, (name, cpu) in self._last.items():
            totals[name] += cpu - self._first.get(key, 0.0)
        return dict(sorted(totals.items(), key=lambda item: -item[1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=float, default=2.0, help="seconds between readings")
    parser.add_argument("--json", help="also write the figures to this file")
    parser.add_argument("pytest", nargs=argparse.REMAINDER, help="-- then pytest's arguments")
    arguments = parser.parse_args()
    pytest_arguments = [value for value in arguments.pytest if value != "--"]
    busy, idle = machine_ticks()
    sampler = Sampler(arguments.every)
    start = time.monotonic()
    status = subprocess.call([sys.executable, "-m", "pytest", *pytest_arguments])
    wall = time.monotonic() - start
    sampler.stop()
    busy_after, idle_after = machine_ticks()
    share = (busy_after - busy) / max(1, (busy_after - busy) + (idle_after - idle))
    used = sampler.used()
    total = sum(used.values())
    print(f"\npytest exit {status}, {wall:.0f} s wall; the machine busy {share:.1%} of it "
          f"({os.cpu_count()} CPUs); CPU seconds by kind of process:")  # fmt: skip
    for name, seconds in used.items():
        print(f"  {seconds:8.0f} s  {seconds / max(total, 1e-9):6.1%}  {name}")
    print(f"  {total:8.0f} s  in all")
    if arguments.json:
        report = {
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "machine": f"{platform.node()} {platform.machine()}, {os.cpu_count()} CPUs",
            "command": " ".join(sys.argv),
            "pytest_exit": status,
            "wall_s": wall,
            "machine_busy": share,
            "cpu_s": used,
        }
        Path(arguments.json).write_text(json.dumps(report, indent=2))
    sys.exit(status)


if __name__ == "__main__":
    main()
