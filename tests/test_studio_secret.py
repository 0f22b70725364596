"""The studio off loopback asks for its secret: without it a page, a websocket or a browser gets
nothing of the studio and cannot move the robot; with it everything works as on loopback.

One simulated robot and one studio bound to 0.0.0.0 (beyond loopback) serve the whole module;
every test talks to it on 127.0.0.1 only. The wrong-secret test waits out the lockout it causes,
so the tests after it are let in again.
"""

from __future__ import annotations

import contextlib
import http.client
import logging
import os
import re
import subprocess
import sys
import time
import urllib.parse
from types import SimpleNamespace

import msgspec
import pytest
import viser
import zstandard
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

import studio_browser
from quadgait.link import RobotClient
from quadgait.link.protocol import is_loopback
from quadgait.studio import Studio
from quadgait.studio import gate as gate_module
from quadgait.studio.gate import FIRST_LOCKOUT, SECRET, check_secret
from quadgait.studio.launch import SimulatedRobot
from replay_recording import trot_then_pace
from studio_browser import CONNECTED, PAGE_TIMEOUT, eventually, slider_row

browser_test = studio_browser.pytestmark  # skipped without Chromium


class Gated:
    """A simulated robot, a studio on it bound to 0.0.0.0, and a client checking the robot."""

    def __init__(self, gaits_dir) -> None:
        self.robot = SimulatedRobot(port=0, gaits_dir=str(gaits_dir))
        self.studio = Studio("127.0.0.1", self.robot.port, host="0.0.0.0", port=0)  # a free one
        self.client = RobotClient("127.0.0.1", self.robot.port, name="test", timeout=60)
        self.base = f"http://127.0.0.1:{self.studio.port}"  # this machine's way in

    def command(self) -> list[float]:
        return self.client.get_state()["command"]

    def close(self) -> None:
        self.client.close()
        self.studio.close()
        self.robot.close()


@pytest.fixture(scope="module")
def gated(tmp_path_factory):
    setup = Gated(tmp_path_factory.mktemp("robot-gaits"))
    yield setup
    setup.close()


@pytest.fixture
def still(gated):
    """The robot standing, before and after the test."""
    gated.client.stop()
    yield gated
    gated.client.stop()


def get(port: int, target: str, cookie: str | None = None) -> http.client.HTTPResponse:
    """GET `target` from the page on this machine's `port`; the body read into `.body`."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    connection.request("GET", target, headers={"Cookie": cookie} if cookie else {})
    response = connection.getresponse()
    response.body = response.read()
    connection.close()
    return response


def messages(raw: bytes) -> list[dict]:
    """The messages in one of viser's websocket frames (zstd-compressed msgpack first)."""
    size, compressed = (int.from_bytes(raw[at : at + 8], "little") for at in (0, 8))
    inner = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + compressed], size)
    return msgspec.msgpack.decode(inner)["messages"]


def drive_over_websocket(url: str, vx: float, wanted: frozenset = frozenset()) -> set[str]:
    """Open the page's websocket as viser's client does, take what it sends for two seconds
    (longer, up to a minute, until the vx Drive slider and messages of the `wanted` types have
    come: a loaded machine sends them later), then set that slider as a browser would; returns
    the types of the messages received."""
    received: list[dict] = []

    def vx_slider() -> dict | None:
        return next(
            (
                message
                for message in received
                if message["type"] == "GuiSliderMessage"
                and message["props"]["label"] == "vx forward m/s"
            ),
            None,
        )

    def complete() -> bool:
        return vx_slider() is not None and wanted <= {message["type"] for message in received}

    with connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None) as socket:
        started = time.monotonic()
        while time.monotonic() < started + 2.0 or (
            not complete() and time.monotonic() < started + 60.0
        ):
            with contextlib.suppress(TimeoutError):
                received += messages(socket.recv(timeout=0.2))
        slider = vx_slider()
        assert slider is not None, "no vx slider among the page's messages"
        camera = {
            "type": "ViewerCameraMessage",
            "wxyz": [1.0, 0.0, 0.0, 0.0],
            "position": [0.0, 0.0, 1.0],
            "fov": 1.0,
            "near": 0.01,
            "far": 100.0,
            "image_height": 600,
            "image_width": 800,
            "look_at": [0.0, 0.0, 0.0],
            "up_direction": [0.0, 0.0, 1.0],
        }
        update = {"type": "GuiUpdateMessage", "uuid": slider["uuid"], "updates": {"value": vx}}
        for message in (camera, update):
            socket.send(msgspec.msgpack.encode(message))
        time.sleep(0.5)  # the page's callbacks run after the message is read
    return {message["type"] for message in received}


# -- the rule --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("host", "loopback"),
    [
        ("127.0.0.1", True),
        ("127.0.0.2", True),
        ("::1", True),
        ("localhost", True),
        ("0.0.0.0", False),
        ("::", False),
        ("192.168.1.20", False),
        ("robot.example.org", False),
    ],
)
def test_only_addresses_of_this_machine_alone_count_as_loopback(host, loopback) -> None:
    assert is_loopback(host) is loopback


def test_a_studio_beyond_loopback_makes_a_secret_and_prints_the_address_that_carries_it(gated):
    secret = gated.studio.secret
    assert SECRET.match(secret) and len(secret) >= 32
    assert gated.studio.url == f"http://0.0.0.0:{gated.studio.port}/?secret={secret}"


@pytest.mark.parametrize("secret", ["short", "with space in it, and more", "é" * 20, "a;b" * 8])
def test_a_secret_that_cannot_go_in_an_address_is_refused(secret) -> None:
    with pytest.raises(ValueError, match="16 to 256 letters, digits") as refused:
        check_secret(secret)
    assert secret not in str(refused.value)  # never repeated back


# -- without the secret: nothing -------------------------------------------------------------------


def test_a_page_without_the_secret_gets_a_refusal_and_nothing_of_the_studio(gated) -> None:
    for target in ("/", "/index.html", "/?secret", "/?darkMode"):
        response = get(gated.studio.port, target)
        assert response.status == 403, target
        assert b"asks for its secret" in response.body
        assert b"<script" not in response.body and len(response.body) < 1000
        assert gated.studio.secret.encode() not in response.body


def test_a_websocket_without_the_secret_is_refused_and_cannot_move_the_robot(still) -> None:
    with pytest.raises(InvalidStatus) as refused:
        drive_over_websocket(f"ws://127.0.0.1:{still.studio.port}/", vx=0.05)
    assert refused.value.response.status_code == 403
    assert still.studio.secret.encode() not in refused.value.response.body
    time.sleep(0.3)
    assert still.command() == [0.0, 0.0, 0.0]


def test_a_websocket_with_a_cookie_of_another_secret_is_refused(gated) -> None:
    """(`FIRST_LOCKOUT` is waited out, as the wrong secret locks this address out a while.)"""
    cookie = f"{gated.studio.gate.cookie}={'x' * 32}"
    with pytest.raises(InvalidStatus) as refused:
        connect(f"ws://127.0.0.1:{gated.studio.port}/", additional_headers={"Cookie": cookie})
    assert refused.value.response.status_code == 403
    time.sleep(FIRST_LOCKOUT + 0.1)


# -- with the secret: everything -------------------------------------------------------------------


def test_with_the_secret_a_websocket_gets_the_scene_and_controls_and_drives_the_robot(still):
    url = f"ws://127.0.0.1:{still.studio.port}/?secret={still.studio.secret}"
    scene_and_controls = frozenset({"MeshMessage", "FrameMessage", "GuiSliderMessage"})
    received = drive_over_websocket(url, vx=0.05, wanted=scene_and_controls)
    assert scene_and_controls <= received
    eventually(lambda: still.command()[0] == pytest.approx(0.05), what="vx 0.05 m/s on the robot")


def test_the_secret_in_the_address_becomes_a_cookie_and_leaves_the_address_bar(gated) -> None:
    secret = gated.studio.secret
    traded = get(gated.studio.port, f"/?darkMode&secret={secret}")
    assert traded.status == 303
    assert traded.getheader("Location") == "/?darkMode="
    cookie = traded.getheader("Set-Cookie")
    name = gated.studio.gate.cookie
    assert cookie.startswith(f"{name}={secret};")
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    page = get(gated.studio.port, "/", cookie=f"other=1; {name}={secret}")
    assert page.status == 200 and b"<html" in page.body[:2000].lower()


def test_a_wrong_secret_is_refused_logged_and_locks_its_address_out_longer_each_time(
    gated, caplog, monkeypatch
) -> None:
    """The gate's clock (its `time.monotonic`) is one the test moves, so that no request of a
    loaded machine comes later than the lockout it is about."""
    clock = [time.monotonic()]  # from now, as the lockouts of the tests before were counted
    monkeypatch.setattr(gate_module, "time", SimpleNamespace(monotonic=lambda: clock[0]))

    def wait(seconds: float) -> None:
        clock[0] += seconds

    caplog.set_level(logging.WARNING, logger="quadgait.studio")
    port, right = gated.studio.port, gated.studio.secret
    wrong = right[::-1] if right[::-1] != right else "x" * len(right)
    assert get(port, f"/?secret={wrong}").status == 403
    # Locked out: not even the right secret is compared for a while.
    locked = get(port, f"/?secret={right}")
    assert locked.status == 429 and int(locked.getheader("Retry-After")) >= 1
    wait(FIRST_LOCKOUT + 0.1)
    assert get(port, f"/?secret={wrong}").status == 403
    wait(FIRST_LOCKOUT + 0.1)
    assert get(port, f"/?secret={right}").status == 429  # the second lockout is twice as long
    wait(FIRST_LOCKOUT + 0.1)
    assert get(port, f"/?secret={right}").status == 303  # and the count starts again
    assert get(port, f"/?secret={wrong}").status == 403
    refusals = [record.getMessage() for record in caplog.records if "refused" in record.message]
    assert refusals[0] == "refused 127.0.0.1: wrong secret (1 in a row; locked out for 0.5 s)"
    assert "refused 127.0.0.1: wrong secret (2 in a row; locked out for 1.0 s)" in refusals
    assert refusals[-1] == "refused 127.0.0.1: wrong secret (1 in a row; locked out for 0.5 s)"
    assert all(right not in text and wrong not in text for text in refusals)
    wait(FIRST_LOCKOUT + 0.1)  # let the tests after this one in: the right secret, let in
    assert get(port, f"/?secret={right}").status == 303


def test_a_replay_beyond_loopback_asks_for_the_secret_too(tmp_path) -> None:
    """`quadgait replay --host 0.0.0.0`, its secret from $QUADGAIT_STUDIO_SECRET."""
    recording = tmp_path / "run.mcap"
    trot_then_pace(recording)
    secret = "replay-secret-0123456789"
    command = [sys.executable, "-m", "quadgait", "replay", str(recording)]
    command += ["--host", "0.0.0.0", "--port", "0"]  # 0: a free port, said in the address
    environment = {**os.environ, "QUADGAIT_STUDIO_SECRET": secret}
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=environment
    )
    try:
        lines = [process.stdout.readline() for _ in range(2)]
        while "open http" not in lines[-2]:
            lines.append(process.stdout.readline())
            assert lines[-1], "".join(lines)
        address = rf"open http://0\.0\.0\.0:(\d+)/\?secret={secret} in a browser"
        announced = re.search(address, lines[-2])
        assert announced, lines[-2]
        port = int(announced.group(1))
        assert "asks for its secret" in lines[-1]
        assert get(port, "/").status == 403
        assert get(port, f"/?secret={secret}").status == 303
    finally:
        process.terminate()
        process.wait(timeout=60)


# -- in a browser ----------------------------------------------------------------------------------


@browser_test
def test_a_browser_without_the_secret_gets_no_studio_and_no_websocket(browser, gated) -> None:
    page = browser.new_page()
    try:
        response = page.goto(gated.base + "/")
        assert response.status == 403
        page.get_by_text("asks for its secret", exact=False).wait_for()
        # Even a script on that page, knowing viser's protocol, gets no message.
        outcome = page.evaluate(
            """([url, protocol]) => new Promise((done) => {
                const socket = new WebSocket(url, [protocol]);
                let received = 0;
                socket.onmessage = () => { received += 1; };
                socket.onerror = () => done({opened: false, received});
                socket.onopen = () => setTimeout(() => done({opened: true, received}), 2000);
            })""",
            [f"ws://127.0.0.1:{gated.studio.port}/", f"viser-v{viser.__version__}"],
        )
        assert outcome == {"opened": False, "received": 0}
        assert page.get_by_text("β power ratio").count() == 0
        assert gated.studio.secret not in page.content()
    finally:
        page.close()


@browser_test
def test_a_browser_with_the_secret_gets_the_studio_and_drives_the_robot(browser, still) -> None:
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.set_default_timeout(PAGE_TIMEOUT)
    try:
        page.goto(f"{still.base}/?secret={still.studio.secret}")
        page.get_by_text("β power ratio").wait_for()
        assert "secret" not in urllib.parse.urlsplit(page.url).query  # traded for the cookie
        assert slider_row(page, "β power ratio").get_by_role("slider").count() == 1
        page.get_by_text(CONNECTED).first.wait_for()  # telemetry arrives
        page.mouse.click(800, 700)  # on the 3D view, away from the panels
        page.keyboard.down("w")
        eventually(lambda: still.command()[0] > 0, what="W drives the robot forward")
        page.keyboard.up("w")
        page.keyboard.press(" ")
        eventually(lambda: still.command() == [0.0, 0.0, 0.0], what="space stops the robot")
    finally:
        page.close()
