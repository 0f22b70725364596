"""Benchmark: what an open studio page costs the machine, with the robot standing and walking.

Run:  .venv/bin/python bench/bench_page.py [--seconds 10] [--light full,plain]
          [--renderer swiftshader,llvmpipe] [--frame-cap 0,10,5]

Starts the simulated ERS-210 (its own process) and the studio, opens the page in Debian's
headless Chromium (1600×1000, WebGL in software, as the tests and a machine without a GPU
draw it), and for `--seconds` each, with the robot standing (stopped) and walking the paper's
trot at 0.1 m/s, counts:
* the CPU time Chromium's GPU process (WebGL, rasterising and compositing, all in software
  here) and its page processes take per second of wall time, read from /proc;
* the frames the page asks to draw per second (its requestAnimationFrame calls: viser draws
  the 3D view on demand, when a scene message or a camera move asks for it);
* the messages the studio sends the page per second: scene messages (each makes the page draw
  its 3D view anew) apart from the controls' and figures' (GUI) updates.
On a 2-core machine a page that draws all the time takes a core from the simulation and from
whatever runs beside it (the test suite's other worker). `--light` measures each way of lighting
the 3D view (`quadgait studio --light`) in turn, each on a new studio and page; `--renderer`
each software WebGL (`RENDERERS`) for each light; `--frame-cap` each limit on the frames a
second the page may draw (0: none; `FRAME_CAP`).
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from playwright.sync_api import sync_playwright
from viser.infra import _infra

from bench_suite_cpu import processes  # the same reading of /proc (bench/ is on the path)
from quadgait.link import RobotClient
from quadgait.studio import Studio
from quadgait.studio.launch import SimulatedRobot

CHROMIUM = os.environ.get("QUADGAIT_CHROMIUM", "/usr/bin/chromium")
RENDERERS = {
    "swiftshader": ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
    "llvmpipe": ["--use-angle=gl-egl", "--ignore-gpu-blocklist"],
}
"""Chromium's arguments for each software WebGL: SwiftShader (Chromium's own, what the tests
use) or Mesa's llvmpipe through ANGLE's EGL backend (Debian's libgl1-mesa-dri, which the tests
install for MuJoCo's renderer)."""
COUNT_FRAMES = """window.__frames = 0;
const __paint = window.requestAnimationFrame.bind(window);
window.requestAnimationFrame = (callback) => { window.__frames++; return __paint(callback); };"""

FRAME_CAP = """(() => {
  const paint = window.requestAnimationFrame.bind(window);
  const unpaint = window.cancelAnimationFrame.bind(window);
  const gap = 1000 / FPS;
  const waiting = new Map();
  let last = 0;
  window.requestAnimationFrame = (callback) => {
    const id = ++last;
    waiting.set(id, setTimeout(() => {
      waiting.set(id, -paint((time) => { waiting.delete(id); callback(time); }));
    }, gap));
    return id;
  };
  window.cancelAnimationFrame = (id) => {
    const handle = waiting.get(id);
    if (handle === undefined) return;
    if (handle < 0) unpaint(-handle); else clearTimeout(handle);
    waiting.delete(id);
  };
})();"""
"""A page script that holds each requestAnimationFrame callback back by 1/FPS s before the next
frame runs it (its ids kept apart from the browser's, so that cancelling still works): at most
FPS frames a second."""


def frame_cap(fps: float) -> str:
    return FRAME_CAP.replace("FPS", repr(float(fps)))


sent: collections.Counter[str] = collections.Counter()
_queue = _infra.WebsockMessageHandler.queue_message


def _counting(self, message) -> None:
    gui = type(message).__name__.startswith("Gui") or "Notification" in type(message).__name__
    sent["gui" if gui else "scene"] += 1
    _queue(self, message)


_infra.WebsockMessageHandler.queue_message = _counting  # a bench's look inside viser


def chromium_cpu() -> dict[str, float]:
    """CPU seconds so far of each kind of Chromium process (gpu, page, other)."""
    used: dict[str, float] = collections.defaultdict(float)
    for _, command, cpu in processes():
        # Chromium rewrites its processes' command lines as one string: looked for inside.
        if not command.startswith(b"/usr/lib/chromium/") and b"chromium" not in command[:80]:
            continue
        kind = "other"
        if b"--type=gpu-process" in command:
            kind = "gpu"
        elif b"--type=renderer" in command:
            kind = "page"
        used[kind] += cpu
    return used


def measure(page, seconds: float) -> dict[str, float]:
    before, frames, messages = chromium_cpu(), page.evaluate("window.__frames"), dict(sent)
    start = time.monotonic()
    time.sleep(seconds)
    elapsed = time.monotonic() - start
    after = chromium_cpu()
    return {
        "gpu_process_cpu": (after["gpu"] - before["gpu"]) / elapsed,
        "page_cpu": (after["page"] - before["page"]) / elapsed,
        "frames_per_s": (page.evaluate("window.__frames") - frames) / elapsed,
        "scene_messages_per_s": (sent["scene"] - messages.get("scene", 0)) / elapsed,
        "gui_messages_per_s": (sent["gui"] - messages.get("gui", 0)) / elapsed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--json", help="also write the figures to this file")
    parser.add_argument(
        "--light", default="full", help="comma-separated: full, plain (studio --light)"
    )
    parser.add_argument(
        "--renderer",
        default="swiftshader",
        help=f"comma-separated software WebGL for Chromium: {', '.join(RENDERERS)}",
    )
    parser.add_argument("--frame-cap", default="0", help="comma-separated fps caps (0: none)")
    arguments = parser.parse_args()
    results = {}
    for renderer in arguments.renderer.split(","):
        for light in arguments.light.split(","):
            for cap in map(float, arguments.frame_cap.split(",")):
                for state, row in measure_page(light, arguments.seconds, renderer, cap).items():
                    results[f"{state}, {light} light, {renderer}, cap {cap:g}"] = row
    print(f"{'robot':<44} {'GPU process':>12} {'page':>6} {'frames/s':>9} {'scene msg/s':>12} "
          f"{'GUI msg/s':>10}")  # fmt: skip
    for state, row in results.items():
        print(
            f"{state:<44} {row['gpu_process_cpu']:>10.2f} c {row['page_cpu']:>4.2f} c "
            f"{row['frames_per_s']:>9.1f} {row['scene_messages_per_s']:>12.1f} "
            f"{row['gui_messages_per_s']:>10.1f}"
        )
    print("(c: cores, CPU seconds per second)")
    if arguments.json:
        report = {
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "machine": f"{platform.node()} {platform.machine()}, {os.cpu_count()} CPUs",
            "command": " ".join(sys.argv),
            "results": results,
        }
        Path(arguments.json).write_text(json.dumps(report, indent=2))


def measure_page(
    light: str, seconds: float, renderer: str = "swiftshader", cap: float = 0.0
) -> dict[str, dict[str, float]]:
    """A new robot, studio lit `light` and page drawn by `renderer`: the figures standing, then
    walking."""
    robot = SimulatedRobot(port=0, gaits_dir=tempfile.mkdtemp())
    studio = Studio("127.0.0.1", robot.port, port=0, light=light)
    client = RobotClient("127.0.0.1", robot.port, name="bench")
    results = {}
    try:
        with sync_playwright() as driver:
            browser = driver.chromium.launch(executable_path=CHROMIUM, args=RENDERERS[renderer])
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            if cap:
                page.add_init_script(frame_cap(cap))
            page.add_init_script(COUNT_FRAMES)
            page.goto(studio.url)
            page.get_by_text("β power ratio").wait_for(timeout=240_000)
            client.load_gait("trot")
            for state, command in (("standing", None), ("walking 0.1 m/s", (0.1, 0.0, 0.0))):
                if command is None:
                    client.stop()
                else:
                    client.set_command(*command)
                time.sleep(3.0)  # the page settles on it
                results[state] = measure(page, seconds)
            browser.close()
    finally:
        client.close()
        studio.close()
        robot.close()
    return results


if __name__ == "__main__":
    main()
