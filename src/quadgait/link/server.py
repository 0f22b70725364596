"""Who may talk to the robot, and how? The TCP server in front of the control loop.

An asyncio server reads each client's lines, decodes them (`quadgait.link.protocol`), does a
change's costly part in a worker thread (`Controller.prepare`, for `robot.PREPARED` requests
only), and queues valid requests for the control loop, which handles each between frames as
soon as it arrives; replies and telemetry come back into a bounded outbox per client, written
by that client's own task. A slow or stalled client only
loses its own telemetry (the oldest is dropped first); it never stalls the loop or the others.
A client that sends too many requests without reading its replies, a line over 64 KiB, or
nothing valid within `idle_timeout` seconds of connecting, is told why and disconnected.

The server binds to 127.0.0.1 by default. Binding any other address needs a token, and then a
client's first message must be `hello` with that token (compared in constant time); refusals
are logged.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import itertools
import logging
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from quadgait import scheduling, stopping
from quadgait.link import protocol
from quadgait.link.robot import PREPARED, Controller

log = logging.getLogger("quadgait.server")

TELEMETRY_BACKLOG = 64
"""Telemetry messages kept per client; older ones are dropped for a slow client."""
REPLY_BACKLOG = 1024
"""Unread replies after which a client is disconnected."""


class _Outbox:
    """One client's pending messages: replies in order, telemetry bounded (oldest dropped)."""

    def __init__(self) -> None:
        self.replies: deque[dict] = deque()
        self.telemetry: deque[dict] = deque(maxlen=TELEMETRY_BACKLOG)
        self.dropped = 0
        self.ready = asyncio.Event()

    def put(self, message: dict[str, Any]) -> None:
        if message.get("type") == "telemetry":
            if len(self.telemetry) == self.telemetry.maxlen:
                self.dropped += 1
            self.telemetry.append(message)
        else:
            self.replies.append(message)
        self.ready.set()

    def take(self) -> dict[str, Any] | None:
        if self.replies:
            return self.replies.popleft()
        if self.telemetry:
            return self.telemetry.popleft()
        self.ready.clear()
        return None


class RobotServer:
    """Serves one `Controller` to many clients over TCP."""

    def __init__(
        self,
        controller: Controller,
        host: str = "127.0.0.1",
        port: int = protocol.DEFAULT_PORT,
        token: str | None = None,
        idle_timeout: float = 300.0,
    ) -> None:
        if not protocol.is_loopback(host) and not token:
            raise ValueError(
                f"binding {host} exposes the robot beyond this machine: give it a token "
                "(--token-file, $QUADGAIT_TOKEN or --token), which every client must present "
                "in its hello"
            )
        self.controller = controller
        self.host, self.port, self.token = host, port, token
        self.idle_timeout = idle_timeout
        self.clients = 0
        self._ids = itertools.count(1)
        self._server: asyncio.Server | None = None
        # `list_gaits` (tens of ms a gait) runs as an ordinary thread, below a real-time link;
        # the quick preparations (a gait change: under a millisecond) on the event loop's pool.
        self._listing = ThreadPoolExecutor(1, "list-gaits", initializer=scheduling.background)

    async def start(self) -> int:
        """Start listening; returns the port (useful with port 0)."""
        self._server = await asyncio.start_server(
            self._serve_client, self.host, self.port, limit=protocol.MAX_LINE
        )
        self.port = self._server.sockets[0].getsockname()[1]
        return self.port

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
        self._listing.shutdown(wait=False, cancel_futures=True)

    async def _serve_client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        client = next(self._ids)
        peer = writer.get_extra_info("peername")
        loop = asyncio.get_running_loop()
        outbox = _Outbox()
        self.clients += 1
        sender = asyncio.create_task(self._send(writer, outbox))

        def deliver(message: dict[str, Any]) -> None:  # called from the control thread
            loop.call_soon_threadsafe(outbox.put, message)

        authenticated = self.token is None
        spoke = False
        try:
            while True:
                # Only a client that has said nothing valid yet can be idle: one that listens to
                # telemetry after subscribing is not.
                line = await self._read_line(
                    reader, outbox, self.idle_timeout if not spoke else None
                )
                if line is None:
                    break
                try:
                    request = protocol.decode(line)
                except protocol.ProtocolError as error:
                    outbox.put(protocol.failure(error))
                    continue
                if not authenticated:
                    if request.type != "hello" or not self._token_matches(request):
                        log.warning("refused %s: no valid token in its first message", peer)
                        outbox.put(
                            _refusal("unauthorized", "send hello with the robot's token first")
                        )
                        break
                    authenticated = True
                if len(outbox.replies) > REPLY_BACKLOG:
                    log.warning("disconnecting %s: %d replies unread", peer, len(outbox.replies))
                    break
                if request.type in PREPARED:  # a change's costly part, off the control loop
                    try:
                        pool = self._listing if request.type == "list_gaits" else None
                        request = await loop.run_in_executor(pool, self.controller.prepare, request)
                    except protocol.ProtocolError as error:
                        error.request_id = request.id
                        outbox.put(protocol.failure(error))
                        continue
                spoke = True
                self.controller.submit(request, deliver, client)
        finally:
            self.controller.forget(client)
            await _drain(outbox, sender)
            self.clients -= 1
            writer.close()
            with contextlib.suppress(ConnectionError):
                await writer.wait_closed()

    async def _read_line(
        self, reader: asyncio.StreamReader, outbox: _Outbox, timeout: float | None
    ) -> bytes | None:
        """The client's next line; None when it is gone or must go (told why, in the outbox)."""
        try:
            return await asyncio.wait_for(reader.readuntil(b"\n"), timeout)
        except asyncio.LimitOverrunError:
            message = f"a line may hold at most {protocol.MAX_LINE} bytes"
            outbox.put(_refusal("line_too_long", message))
        except (asyncio.IncompleteReadError, ConnectionError):
            pass  # disconnected, perhaps in the middle of a line
        except TimeoutError:
            outbox.put(_refusal("idle", f"nothing received for {self.idle_timeout:g} s"))
        return None

    def _token_matches(self, request: protocol.Request) -> bool:
        given = request.fields.get("token", "")
        return hmac.compare_digest(given.encode(), (self.token or "").encode())

    async def _send(self, writer: asyncio.StreamWriter, outbox: _Outbox) -> None:
        try:
            while True:
                message = outbox.take()
                if message is None:
                    await outbox.ready.wait()
                    continue
                writer.write(protocol.encode(message))
                await writer.drain()
        except (ConnectionError, asyncio.CancelledError):
            pass


def _refusal(code: str, message: str) -> dict[str, Any]:
    return protocol.failure(protocol.ProtocolError(code, message))


async def _drain(outbox: _Outbox, sender: asyncio.Task, seconds: float = 0.5) -> None:
    """Let the last replies (a refusal's reason) go out, briefly, then stop the sender."""
    deadline = asyncio.get_running_loop().time() + seconds
    while outbox.replies and asyncio.get_running_loop().time() < deadline:
        await asyncio.sleep(0.01)
    sender.cancel()
    with contextlib.suppress(asyncio.CancelledError):
        await sender


def serve(
    controller: Controller,
    host: str = "127.0.0.1",
    port: int = protocol.DEFAULT_PORT,
    token: str | None = None,
    announce=print,
) -> None:  # announce(message, flush=...) prints by default
    """Run the control loop and the server until interrupted (Ctrl-C, or SIGTERM: either way
    the loop stops and a recording is finished). With `controller.priority` the server's
    thread, which hands requests to the loop, asks for real-time scheduling too."""
    server = RobotServer(controller, host, port, token)
    if controller.priority:
        scheduling.raise_priority("the robot link")
    stop = stopping.StopOnSignal("stopping the robot")

    async def main() -> None:
        stopped = asyncio.Event()
        loop = asyncio.get_running_loop()
        stop.on_request(lambda: loop.call_soon_threadsafe(stopped.set))
        bound = await server.start()
        announce(f"quadgait robot {controller.robot.name} listening on {host}:{bound}", flush=True)
        controller.start()
        try:
            if not stop.requested:
                await stopped.wait()
        finally:
            await server.close()

    try:
        with stop:
            asyncio.run(main())
    finally:
        controller.stop()
        timing = controller.timing.as_dict()
        announce(f"stopped after {timing['frames']} frames, {timing['overruns']} overruns")
