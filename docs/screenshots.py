"""Make the README's pictures of the studio, in Chromium.

    .venv/bin/python docs/screenshots.py          # writes docs/images/studio*.png

Starts the simulated robot and the studio, drives a trot forward and turning in headless
Chromium (Debian's, at /usr/bin/chromium), and takes screenshots of the page. (The paper's
figures in docs/figures/ are drawn with `quadgait plot`.)
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

from quadgait.studio import Studio
from quadgait.studio.launch import SimulatedRobot

IMAGES = Path(__file__).parent / "images"
CHROMIUM = "/usr/bin/chromium"


def studio_pictures() -> None:
    with tempfile.TemporaryDirectory() as gaits:
        robot = SimulatedRobot(port=0, gaits_dir=gaits)
        studio = Studio("127.0.0.1", robot.port, port=0)
        try:
            with sync_playwright() as driver:
                browser = driver.chromium.launch(
                    executable_path=CHROMIUM,
                    args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
                )
                page = browser.new_page(viewport={"width": 1600, "height": 1000})
                page.set_default_timeout(90_000)
                page.goto(studio.url)
                page.get_by_text("β power ratio").wait_for()
                _close_notifications(page)
                studio.drive(vx=0.15, wz=0.2)
                time.sleep(8)  # a few strides: traces and live plots fill in
                page.screenshot(path=str(IMAGES / "studio.png"))
                page.get_by_role("tab", name="Live").click()
                page.get_by_role("tab", name="Drive").click()
                time.sleep(3)
                page.screenshot(path=str(IMAGES / "studio-live.png"))
                browser.close()
        finally:
            studio.close()
            robot.close()


def _close_notifications(page) -> None:
    time.sleep(2)
    for button in page.locator(".mantine-Notification-root button").all():
        button.click()


if __name__ == "__main__":
    IMAGES.mkdir(parents=True, exist_ok=True)
    studio_pictures()
    print(f"wrote {', '.join(sorted(p.name for p in IMAGES.glob('*.png')))} in {IMAGES}")
