"""What the studio's browser tests share: a robot and a studio, Chromium, a page, helpers.

`tests/conftest.py` makes its fixtures (`running`, `browser`, `page`) every test module's; a
browser test module imports the helpers and `pytestmark` (skip without Chromium). Debian's
Chromium, headless, driven by Playwright; screenshots go to `test-artifacts/` (or
$QUADGAIT_ARTIFACTS) for a person to look at.
"""

from __future__ import annotations

import contextlib
import os
import re
import socket
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from quadgait.link import RobotClient
from quadgait.studio import Studio
from quadgait.studio.launch import SimulatedRobot
from quadgait.studio.scene import TORSO_COLOUR

CHROMIUM = Path(os.environ.get("QUADGAIT_CHROMIUM", "/usr/bin/chromium"))
ARTIFACTS = Path(
    os.environ.get("QUADGAIT_ARTIFACTS", Path(__file__).parent.parent / "test-artifacts")
)
# WebGL without a GPU: drawn in software.
BROWSER_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
"""Chromium draws WebGL with SwiftShader, its own software renderer. Mesa's llvmpipe
(`--use-angle=gl-egl --ignore-gpu-blocklist`) drew the page 1.5-1.9 times as fast
(bench/bench_page.py --renderer, docs/performance.md), but in four fresh clones with it two old
browser tests failed by chance that had not before; kept out until those races are mended."""
CONNECTED = re.compile(r"· (walking|standing, ready to walk)")
"""The status line of a page connected to a robot whose walk is in charge (stepping or standing)."""
PAGE_TIMEOUT = 240_000
"""ms: a liveness deadline for a page's load and its steps. The first load ships plotly.js (3 MB)
to a software-rendered page; with two pages open while another worker's Chromium and robots
run, CI saw loads take 78 s and one pass 90 s (issue 20's measured cost of software WebGL)."""

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason=f"needs Debian's chromium at {CHROMIUM} (.ci/run installs it)"
)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


PATIENCE = 60.0
"""s: the least a test waits for something to happen by itself (a liveness deadline). Machines
that run the suite are shared and loaded; how fast it happens is a benchmark's (bench/)."""


def eventually(
    check: Callable[[], bool], seconds: float = 10.0, what: str = "", show=lambda: ""
) -> None:
    """Wait until `check()` holds: `seconds` is how long it takes on an idle machine at most,
    but the wait is at least `PATIENCE`, so that a loaded machine fails no test by chance."""
    waited = max(seconds, PATIENCE)
    deadline = time.monotonic() + waited
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.1)
    raise AssertionError(f"not within {waited:g} s: {what} {show()}")


def shown(page, text: str, what: str, show=lambda: "") -> None:
    """Wait for `text` on the page, as `locator.wait_for` does; if it never shows, save a
    screenshot (`failed-<what>`) and fail saying `what` was awaited and what `show()` reports
    (the robot's and the studio's side), so that a failure met once can be read afterwards."""
    from playwright.sync_api import TimeoutError as PageTimeout

    try:
        page.get_by_text(text, exact=False).first.wait_for(timeout=PAGE_TIMEOUT)
    except PageTimeout:
        with contextlib.suppress(Exception):
            screenshot(page, f"failed-{what.replace(' ', '-')}")
        raise AssertionError(
            f"not shown within {PAGE_TIMEOUT / 1000:g} s: {text!r} ({what}); {show()}"
        ) from None


LIGHT = "plain"
"""How the shared studio lights its 3D view (`quadgait studio --light`). Plain: Chromium here
draws WebGL in software, and with the full light's shadows and environment map its page drew
about half as many frames a second (bench/bench_page.py --light); every click, key and
screenshot waits on the page's frames, and a browser module took about 40% longer
(test_studio_trust_browser.py alone, 204 s against 142 s). The replays and the studio the
Servos tab's test starts (`--light plain`) use it too; the module that judges the look at both
window sizes (test_studio_display_browser.py) keeps the full light, as a user starts it."""


class Running:
    """A simulated robot process, a studio on it, and a client for checking the robot."""

    def __init__(self, gaits_dir: Path, light: str = LIGHT) -> None:
        self.robot = SimulatedRobot(port=0, gaits_dir=str(gaits_dir))
        self.studio = Studio("127.0.0.1", self.robot.port, port=0, light=light)  # 0: a free port
        self.client = RobotClient("127.0.0.1", self.robot.port, name="test", timeout=PATIENCE)

    def gait(self) -> dict:
        return self.client.get_state()["gait_parameters"]

    def close(self) -> None:
        self.client.close()
        self.studio.close()
        self.robot.close()


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    setup = Running(tmp_path_factory.mktemp("robot-gaits"))
    yield setup
    setup.close()


@pytest.fixture(scope="module")
def browser():
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as driver:
        launched = driver.chromium.launch(executable_path=str(CHROMIUM), args=BROWSER_ARGS)
        yield launched
        launched.close()


def open_studio(browser, studio: Studio):
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.set_default_timeout(PAGE_TIMEOUT)
    page.goto(studio.url)
    page.get_by_text("β power ratio").wait_for()
    return page


@pytest.fixture
def page(browser, running):
    running.client.load_gait("trot")  # each test starts from the same gait
    running.client.stop()
    opened = open_studio(browser, running.studio)
    yield opened
    opened.close()


def screenshot(page, name: str) -> bytes:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return page.screenshot(path=str(ARTIFACTS / f"studio-{name}.png"))


def slider_row(page, label: str):
    """The row of one viser control: a slider's track (role=slider) and number box, or a box."""
    return page.locator(
        f'xpath=//label[normalize-space(text())="{label}"]'
        '/ancestor::div[contains(@class, "mantine-Flex-root")][1]'
    )


def sent(page) -> None:
    """Wait until the page has sent the server what was just done on it.

    viser's client sends every control's changes through one 50 ms throttle that keeps only the
    latest message: a click within 50 ms of a slider's move can replace the move, and a move
    within 50 ms of a click the click (`bench/bench_page_throttle.py`). A person is seldom that
    quick; a test always is. A timer set now fires after the throttle's pending ones, so when it
    has fired, what was pending has gone out."""
    page.evaluate("() => new Promise(done => setTimeout(done, 120))")


def row(page, label: str):
    """The row of one control by its whole label (`slider_row` reads only the label's first
    text node; viser breaks "m/s" and "fl_knee" into several)."""
    return page.locator(
        f'xpath=//label[normalize-space(.)="{label}"]'
        '/ancestor::div[contains(@class, "mantine-Flex-root")][1]'
    )


def robot_pixels(png: bytes) -> int:
    """How many pixels in the 3D view have the torso's hue (orange: red well above blue)."""
    import io

    from matplotlib import image

    pixels = (image.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)
    view = pixels[150:950, 480:1180]  # between the figures panel and the control panel
    red, green, blue = view[..., 0], view[..., 1], view[..., 2]
    assert TORSO_COLOUR[0] > TORSO_COLOUR[2]
    return int(((red - blue > 50) & (red - green > 30) & (red > 120)).sum())
