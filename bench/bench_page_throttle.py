"""Measurement: does the page lose a control's change when another control's follows within 50 ms?

Run:  .venv/bin/python bench/bench_page_throttle.py [--tries 20]

viser's client sends every control's changes through one throttle (50 ms) that keeps only the
latest message: a message that finds the throttle open goes out at once and closes it for
50 ms, and of those that come while it is closed only the last goes out. This starts a bare
viser page with a slider and a button, opens it in Debian's headless Chromium, and `--tries`
times steps the slider, clicks the button and steps the slider again, quickly (as a script or a
person's quick hands do), then counts the clicks the server heard. The studio's README says
what was measured and what a script must do.
"""

from __future__ import annotations

import argparse
import socket
import time

import viser
from playwright.sync_api import sync_playwright

from bench_page import ARGS, CHROMIUM  # Debian's Chromium, WebGL in software


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=20)
    args = parser.parse_args()
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    server.gui.add_slider("knee", min=0, max=1000, step=1, initial_value=0)
    heard: list[int] = []
    server.gui.add_button("Add").on_click(lambda _: heard.append(1))
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page()
            page.goto(f"http://127.0.0.1:{port}")
            button = page.get_by_role("button", name="Add")
            button.wait_for()
            thumb = page.get_by_role("slider").first
            for _ in range(args.tries):
                thumb.press("ArrowRight")  # goes out; the throttle closes for 50 ms
                button.evaluate("b => b.click()")  # waits while the throttle is closed ...
                thumb.press("ArrowRight")  # ... and is replaced by this step if it comes in time
                time.sleep(0.3)  # the throttle open again
            time.sleep(1.0)
            browser.close()
    finally:
        server.stop()
    print(f"clicks heard by the server: {len(heard)} of {args.tries}")


if __name__ == "__main__":
    main()
