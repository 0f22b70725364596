"""Benchmark of the studio: how fast a change on the page reaches the robot, and what it costs.

Run:  .venv/bin/python bench/bench_studio.py [--seconds 30] [--changes 20]

Starts the simulated ERS-210 (its own process) and the studio, then in headless Chromium:
* page -> robot: a β slider key press, from the moment the page has the key event, until the
  robot's reply (sent when the robot commits the change, before the frame that uses it) —
  the whole path: browser, viser, the studio's sender, TCP, the robot's validation; split
  into key -> the studio's callback (browser and viser), callback -> the robot's reply; and
  until the robot's state shows it; Playwright's own dispatch of the key is reported apart;
* the same presses again with the 3D view's pose updates stopped: what the page's own
  rendering costs the path (the browser renders WebGL in software here, on the same cores);
* the studio's cost: the time it spends on each telemetry message (3D pose, traces, plots),
  in wall time and in its thread's own CPU time, and the telemetry rate it keeps up with; and
  the time its figures take to redraw after each β change (only what the change alters is
  rebuilt, from the step limits the robot sent);
* the robot's frame overruns over `--seconds` without a page open and then with one open,
  measured in the same run (the machine's two cores are shared by all of it).
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from playwright.sync_api import sync_playwright

from quadgait.link import RobotClient
from quadgait.studio import Studio
from quadgait.studio.launch import SimulatedRobot


def overruns(client: RobotClient, seconds: float) -> tuple[int, int]:
    """(late frames, frames) the robot counted over the next `seconds`."""
    before = client.get_state()["timing"]
    time.sleep(seconds)
    after = client.get_state()["timing"]
    return after["overruns"] - before["overruns"], after["frames"] - before["frames"]


KEY_CLOCK = """() => {
    window.__keydowns = [];
    document.addEventListener('keydown',
        () => window.__keydowns.push(performance.timeOrigin + performance.now()), true);
}"""
"""Notes the wall-clock time (ms) at which the page receives each key press: the start of the
path a user's key press takes (Playwright's own dispatch to the page, 14–33 ms on this machine,
is not part of it)."""


def presses(count: int, page, thumb, marks: dict[str, list[float]], client: RobotClient):
    """Press the β slider's arrow keys `count` times: (key → the robot has it, key → the
    studio's callback, key → the robot's reply, Playwright's press → the page's key event) in s
    for each press, from the moment the page has the key. The robot's state is asked once the
    reply is in (polling it from this process would load the studio's)."""
    latencies, callbacks, replies, dispatch = [], [], [], []
    offset = time.time() - time.perf_counter()  # wall clock (the page's) from perf_counter
    for index in range(count):
        for kind in marks.values():
            kind.clear()
        key = "ArrowRight" if index % 2 == 0 else "ArrowLeft"
        before = client.get_state()["gait_parameters"]["power_ratio"]
        page.evaluate("() => { window.__keydowns = []; }")
        asked = time.perf_counter()
        thumb.press(key)
        while not marks["reply"]:
            time.sleep(0.001)
            if time.perf_counter() - asked > 5:
                raise SystemExit("a β change got no reply from the robot in 5 s")
        while client.get_state()["gait_parameters"]["power_ratio"] == before:
            time.sleep(0.002)
            if time.perf_counter() - asked > 5:
                raise SystemExit("a β change did not reach the robot in 5 s")
        done = time.perf_counter()
        pressed = page.evaluate("() => window.__keydowns[0]") / 1000 - offset
        latencies.append(done - pressed)
        callbacks.append(marks["callback"][0] - pressed)
        replies.append(marks["reply"][0] - pressed)
        dispatch.append(pressed - asked)
        time.sleep(0.3)
    return latencies, callbacks, replies, dispatch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--changes", type=int, default=20)
    arguments = parser.parse_args()

    with tempfile.TemporaryDirectory() as gaits:
        robot = SimulatedRobot(port=0, gaits_dir=gaits)
        studio = Studio("127.0.0.1", robot.port, port=0)
        handling: list[float] = []
        session = studio.session
        original = session._on_telemetry

        cpu: list[float] = []  # the same, in the handling thread's own CPU time

        def timed(message):
            started, used = time.perf_counter(), time.thread_time()
            original(message)
            handling.append(time.perf_counter() - started)
            cpu.append(time.thread_time() - used)

        session._on_telemetry = timed
        redraws: list[float] = []
        draw = studio.figures.draw

        def timed_draw():
            started = time.perf_counter()
            draw()
            redraws.append(time.perf_counter() - started)

        studio.figures.draw = timed_draw
        # Where a change's time goes: the page's callback (browser + viser), the reply.
        marks: dict[str, list[float]] = {"callback": [], "reply": []}
        put, send = session.outbox.put, session.client.set_gait

        def marked_put(gait=None, command=None, action=None):
            if gait:
                marks["callback"].append(time.perf_counter())
            put(gait, command, action)

        def marked_send(**changes):
            result = send(**changes)
            marks["reply"].append(time.perf_counter())
            return result

        session.outbox.put, session.client.set_gait = marked_put, marked_send
        client = RobotClient("127.0.0.1", robot.port, name="bench")
        client.set_command(vx=0.1)
        try:
            alone = overruns(client, arguments.seconds)
            with sync_playwright() as driver:
                browser = driver.chromium.launch(
                    executable_path="/usr/bin/chromium",
                    args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
                )
                page = browser.new_page(viewport={"width": 1600, "height": 1000})
                page.set_default_timeout(90_000)
                page.goto(studio.url)
                page.get_by_text("β power ratio").wait_for()
                time.sleep(5)
                handling.clear()
                started = time.monotonic()
                watched = overruns(client, arguments.seconds)
                rate = len(handling) / (time.monotonic() - started)
                costs, cpu_costs = np.array(handling), np.array(cpu)
                thumb = page.locator(
                    'xpath=//label[normalize-space(text())="β power ratio"]'
                    '/ancestor::div[contains(@class, "mantine-Flex-root")][1]//*[@role="slider"]'
                )
                thumb.focus()
                redraws.clear()
                page.evaluate(KEY_CLOCK)
                latencies, callbacks, replies, dispatch = presses(
                    arguments.changes, page, thumb, marks, client
                )
                # The cause, measured: the same presses with the 3D view's pose updates stopped
                # (the page then renders only on its own 1 s heartbeat).
                show = studio.scene.show
                studio.scene.show = lambda torso, joints: None
                time.sleep(1.0)
                _, paused_callbacks, paused_replies, _ = presses(
                    arguments.changes, page, thumb, marks, client
                )
                studio.scene.show = show
                browser.close()
        finally:
            client.close()
            studio.close()
            robot.close()

    latency = np.array(latencies)

    def spread(values: list[float]) -> dict[str, float]:
        values = np.array(values) * 1000
        return {
            "p50": round(float(np.percentile(values, 50)), 1),
            "p90": round(float(np.percentile(values, 90)), 1),
            "max": round(float(values.max()), 1),
        }

    result = {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": f"{platform.node()} {platform.machine()}, {platform.python_version()}",
        "command": "bench/bench_studio.py " + " ".join(sys.argv[1:]),
        "page_to_robot_ms": {**spread(latencies), "n": len(latency)},
        "key_to_studio_callback_ms": spread(callbacks),
        "key_to_robot_reply_ms": spread(replies),
        "playwright_press_to_page_key_ms": spread(dispatch),
        "studio_callback_to_robot_reply_ms": spread(
            [reply - callback for reply, callback in zip(replies, callbacks, strict=True)]
        ),
        "studio_per_telemetry_ms": {
            "p50": round(float(np.percentile(costs, 50)) * 1000, 2),
            "p99": round(float(np.percentile(costs, 99)) * 1000, 2),
        },
        "studio_per_telemetry_cpu_ms": {
            "p50": round(float(np.percentile(cpu_costs, 50)) * 1000, 2),
            "p99": round(float(np.percentile(cpu_costs, 99)) * 1000, 2),
        },
        "with_3d_paused": {
            "key_to_studio_callback_ms": spread(paused_callbacks),
            "key_to_robot_reply_ms": spread(paused_replies),
        },
        "telemetry_handled_hz": round(rate, 1),
        "figure_redraw_ms": {**spread(redraws), "n": len(redraws)} if redraws else None,
        "robot_overruns_without_page": {"late": alone[0], "frames": alone[1]},
        "robot_overruns_with_page": {"late": watched[0], "frames": watched[1]},
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
