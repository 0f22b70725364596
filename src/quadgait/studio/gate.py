"""Who may open the studio's page? Off loopback, only a browser that presents its secret.

A studio bound beyond this machine (`--host 0.0.0.0`, or any address but 127.0.0.0/8, ::1 and
localhost: `quadgait.link.protocol.is_loopback`) would hand the robot to anyone who reaches
its port. There `Studio` serves viser on a loopback port only, and `Gate` listens on the
address asked for in front of it. The gate admits a request that carries the secret, as the
query of the address the studio prints (`http://HOST:PORT/?secret=...`) or as the cookie that
address leaves (`quadgait-studio-PORT`: HttpOnly, SameSite=Strict), and relays it to viser: the
page (HTTP) and its websocket (scene, controls, telemetry, commands), message by message.
Anything else gets a short page saying what is missing, and no byte of the studio's; the
websocket's opening handshake is refused (HTTP 403), so nothing can be sent either.

Secrets are compared in constant time (`hmac.compare_digest`). Each refusal is logged with the
client's address. A wrong secret locks its address out for `FIRST_LOCKOUT` seconds, doubling
with each wrong one after it up to `LONGEST_LOCKOUT`; while locked out, an address's secrets
are not even compared (HTTP 429), so many connections at once guess no faster than one.

On this machine viser's own loopback port still serves the page without a secret, as the
robot's own link on loopback needs no token: whoever can log in here is trusted with both.
"""

from __future__ import annotations

import asyncio
import hmac
import http
import http.client
import logging
import re
import secrets
import threading
import time
import urllib.parse
from dataclasses import dataclass

import websockets.asyncio.client
import websockets.asyncio.server
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed, InvalidHandshake
from websockets.http11 import Request, Response

log = logging.getLogger("quadgait.studio")

SECRET = re.compile(r"^[A-Za-z0-9_~.-]{16,256}$")
"""A secret the page may ask for: 16 to 256 characters that go unescaped in an address and a
cookie (letters, digits, `-`, `_`, `.`, `~`)."""
FIRST_LOCKOUT = 0.5
"""Seconds an address waits after a wrong secret; doubled for each wrong one that follows."""
LONGEST_LOCKOUT = 60.0
"""Seconds: the lockout grows no longer than this."""
MAX_ADDRESSES = 10_000
"""Addresses with wrong secrets kept before those no longer locked out are forgotten."""
MAX_MESSAGE = 50 * 1024 * 1024
"""Bytes: the largest websocket message relayed, as viser's own server takes."""
PAGE_TIMEOUT = 30.0
"""Seconds to fetch the page from viser (on this machine: 800 kB)."""

ASK = "This studio asks for its secret: open the address it printed, ending in ?secret=…"
WRONG = "That is not this studio's secret: open the address it printed when it started."
LOCKED = "Too many wrong secrets from this address: try again in {:.0f} s."


def new_secret() -> str:
    """A secret for one run of the studio: 32 URL-safe characters (192 random bits)."""
    return secrets.token_urlsafe(24)


def check_secret(secret: str) -> str:
    """`secret` if the page can ask for it; ValueError saying what a secret must be if not."""
    if not SECRET.match(secret):
        raise ValueError(
            "the studio's secret must be 16 to 256 letters, digits, '-', '_', '.' or '~' "
            "(it goes in an address and a cookie); the one given is not"
        )
    return secret


def secret_note(host: str, made_up: bool) -> str:
    """What the command says under the address of a page that asks for its secret."""
    keep = (
        " (a new one each start: --secret-file or $QUADGAIT_STUDIO_SECRET keeps one)"
        if made_up
        else ""
    )
    return (
        f"the page on {host} asks for its secret, which that address carries{keep}: give it "
        "only to those you trust with the robot; a page without it gets nothing"
    )


@dataclass
class _Failures:
    """One address's wrong secrets in a row, and when it may try again (monotonic s)."""

    count: int = 0
    until: float = 0.0


class Gate:
    """Serves the viser page on this machine's `page_port` at http://host:port, only with
    `secret`. `port` 0 takes a free one (then `port` says which); a port in use is OSError."""

    def __init__(self, host: str, port: int, page_port: int, secret: str) -> None:
        self.secret = check_secret(secret)
        self.host, self.page_port = host, page_port
        self._failures: dict[str, _Failures] = {}
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="studio-gate", daemon=True
        )
        self._thread.start()
        try:
            self._server = self._call(self._start(host, port))
        except BaseException:
            self._stop_loop()
            raise
        self.port = self._server.sockets[0].getsockname()[1]
        self.cookie = f"quadgait-studio-{self.port}"

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/?secret={self.secret}"

    def close(self) -> None:
        async def stop() -> None:
            self._server.close()  # and every connection through the gate
            await self._server.wait_closed()

        try:
            self._call(stop(), timeout=15.0)
        except TimeoutError:  # a browser that never acknowledged the close: the loop ends it
            log.warning("the studio's gate closed without waiting for every page")
        finally:
            self._stop_loop()

    def _call(self, coroutine, timeout: float | None = None):
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result(timeout)

    def _stop_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5.0)
        if not self._thread.is_alive():
            self._loop.close()

    async def _start(self, host: str, port: int) -> websockets.asyncio.server.Server:
        try:
            return await websockets.asyncio.server.serve(
                self._relay,
                host,
                port,
                process_request=self._admit,
                # viser's client offers one subprotocol, its version; viser checks it.
                select_subprotocol=lambda _, offered: offered[0] if offered else None,
                max_size=MAX_MESSAGE,
                compression=None,
            )
        except OSError:
            raise OSError(
                f"port {port} is in use (another studio?): stop what uses it, or give the "
                "studio another with --port"
            ) from None

    # -- who may come in -------------------------------------------------------------------------

    async def _admit(self, connection, request: Request) -> Response | None:
        """websockets' `process_request`: None lets a websocket open; a Response answers."""
        address = str(connection.remote_address[0])
        path, _, query = request.path.partition("?")
        fields = urllib.parse.parse_qsl(query, keep_blank_values=True)
        given = next((value for name, value in reversed(fields) if name == "secret"), None)
        given = given or self._cookie(request.headers)  # an empty one is none, not a guess
        if not given:
            log.warning("refused %s: no secret (%s %s)", address, _kind(request), path)
            return _page_of_text(http.HTTPStatus.FORBIDDEN, ASK)
        failures = self._failures.get(address)
        now = time.monotonic()
        if failures is not None and now < failures.until:
            wait = failures.until - now
            log.warning("refused %s: locked out for %.1f s more, not checked", address, wait)
            response = _page_of_text(http.HTTPStatus.TOO_MANY_REQUESTS, LOCKED.format(wait))
            response.headers["Retry-After"] = str(max(1, round(wait)))
            return response
        if not hmac.compare_digest(given.encode(), self.secret.encode()):
            if len(self._failures) > MAX_ADDRESSES:  # forget the addresses let in again
                self._failures = {a: f for a, f in self._failures.items() if f.until > now}
            failures = self._failures.setdefault(address, _Failures())
            failures.count += 1
            lockout = min(LONGEST_LOCKOUT, FIRST_LOCKOUT * 2 ** (failures.count - 1))
            failures.until = now + lockout
            log.warning(
                "refused %s: wrong secret (%d in a row; locked out for %.1f s)",
                address,
                failures.count,
                lockout,
            )
            return _page_of_text(http.HTTPStatus.FORBIDDEN, WRONG)
        self._failures.pop(address, None)
        if request.headers.get("Upgrade", "").lower() == "websocket":
            return None
        if any(name == "secret" for name, _ in fields):
            # Trade the secret in the address for a cookie, and take it out of the address bar
            # (and of the Referer of anything the page loads).
            rest = urllib.parse.urlencode([(n, v) for n, v in fields if n != "secret"])
            headers = Headers()
            headers["Location"] = path + (f"?{rest}" if rest else "")
            cookie = f"{self.cookie}={self.secret}; Path=/; HttpOnly; SameSite=Strict"
            headers["Set-Cookie"] = cookie
            headers["Cache-Control"] = "no-store"
            headers["Content-Length"] = "0"
            return Response(http.HTTPStatus.SEE_OTHER, "See Other", headers, b"")
        return await asyncio.to_thread(self._fetch, request)

    def _cookie(self, headers: Headers) -> str | None:
        for line in headers.get_all("Cookie"):
            for pair in line.split(";"):
                name, _, value = pair.strip().partition("=")
                if name == self.cookie:
                    return value
        return None

    def _fetch(self, request: Request) -> Response:
        """The page (or any file viser serves) from viser on this machine."""
        connection = http.client.HTTPConnection("127.0.0.1", self.page_port, timeout=PAGE_TIMEOUT)
        try:
            wanted = {"Accept-Encoding": request.headers.get("Accept-Encoding", "identity")}
            connection.request("GET", request.path, headers=wanted)
            answer = connection.getresponse()
            body = answer.read()
        finally:
            connection.close()
        headers = Headers()
        for name in ("Content-Type", "Content-Encoding"):
            if answer.getheader(name):
                headers[name] = answer.getheader(name)
        headers["Content-Length"] = str(len(body))
        headers["Cache-Control"] = "no-store"
        return Response(answer.status, answer.reason, headers, body)

    # -- what comes in ---------------------------------------------------------------------------

    async def _relay(self, browser: websockets.asyncio.server.ServerConnection) -> None:
        """Carry an admitted websocket's messages to viser and back until either side closes."""
        offered = [browser.subprotocol] if browser.subprotocol else None
        try:
            async with websockets.asyncio.client.connect(
                f"ws://127.0.0.1:{self.page_port}",
                subprotocols=offered,
                max_size=None,
                compression=None,
                ping_interval=None,  # on this machine
            ) as page:
                both = [
                    asyncio.create_task(_forward(browser, page)),
                    asyncio.create_task(_forward(page, browser)),
                ]
                await asyncio.wait(both, return_when=asyncio.FIRST_COMPLETED)
                for task in both:
                    task.cancel()
                await asyncio.gather(*both, return_exceptions=True)
                if page.close_code not in (None, 1000, 1005, 1006):  # viser's reason (a version)
                    await browser.close(page.close_code, page.close_reason or "")
        except (OSError, InvalidHandshake) as error:
            log.warning("the studio's page did not answer the gate: %s", error)
            await browser.close(1011, "the studio's page is not there")


async def _forward(source, sink) -> None:
    try:
        async for message in source:
            await sink.send(message)
    except ConnectionClosed:
        pass


def _kind(request: Request) -> str:
    return "websocket" if request.headers.get("Upgrade", "").lower() == "websocket" else "page"


def _page_of_text(status: http.HTTPStatus, text: str) -> Response:
    """A refusal: a short page of text, and nothing of the studio's."""
    body = (
        "<!doctype html><meta charset=utf-8><title>quadgait studio</title>"
        f"<p style='font: 16px sans-serif; margin: 2em'>{text}</p>"
    ).encode()
    headers = Headers()
    headers["Content-Type"] = "text/html; charset=utf-8"
    headers["Content-Length"] = str(len(body))
    headers["Cache-Control"] = "no-store"
    return Response(status, status.phrase, headers, body)
