"""How does the studio record a run? The Record button, and what the robot says of its recording.

`RecordButton` (in the Drive tab) asks the robot to start or stop recording every motion frame
(`start_recording` / `stop_recording`, docs/protocol.md): the click only puts the wish in the
session's outbox, and the sender thread asks the robot. The file is the robot's, in its
recordings directory (`quadgait robot --recordings-dir`). What the button and the line under
it show comes from the robot: telemetry's `recording` while one runs (file, frames, dropped,
the error that stopped it), the robot's reply when it stopped, its refusal in red.
"""

from __future__ import annotations

import time
from typing import Any

import viser

from quadgait.studio.session import Outbox

RED = "#c92a2a"
SETTLE = 1.0
"""s after the robot's answer during which telemetry sent before it is not believed."""


def recording_text(
    status: dict[str, Any] | None, last: dict[str, Any] | None, error: str | None
) -> str:
    """The line under the Record button: the recording running (`status`, telemetry's), else
    the last one finished (`last`, the robot's reply), and the robot's refusal (`error`)."""
    lines = []
    if status is not None:
        lines.append(
            f"**recording** to `{status['path']}`: {status['frames']} frames, "
            f"{status['dropped']} dropped"
        )
        if status.get("error"):
            lines.append(_red(f"the recording stopped: {status['error']}"))
    elif last is not None:
        lines.append(
            f"last recording: {last['frames']} frames, {last['dropped']} dropped; "
            f"watch it with `quadgait replay {last['path']}`"
        )
        if last.get("error"):
            lines.append(_red(f"it stopped early: {last['error']}"))
    else:
        lines.append("Record every frame on the robot, to open in Foxglove or `quadgait replay`.")
    if error:
        lines.append(_red(f"The robot refused: {error}"))
    return "  \n".join(lines)


def _red(text: str) -> str:
    return f'<span style="color:{RED}">⚠️ {text}</span>'


class RecordButton:
    """Record / Stop recording, and the recording's state, in the current GUI container."""

    def __init__(self, gui: viser.GuiApi, outbox: Outbox) -> None:
        self.outbox = outbox
        self.status: dict[str, Any] | None = None  # telemetry's: a recording runs
        self.last: dict[str, Any] | None = None  # the last one stopped, as the robot said
        self.error: str | None = None  # the robot's last refusal
        self._answered = -SETTLE  # time.monotonic() of the robot's last answer
        self.button = gui.add_button(
            "Record",
            icon=viser.Icon.PLAYER_RECORD,
            color="red",
            hint="record every frame on the robot (its --recordings-dir), as MCAP",
        )
        self.text = gui.add_markdown(recording_text(None, None, None))
        self.button.on_click(lambda _: self.click())

    def click(self) -> None:
        """Ask the robot to start recording, or to stop the recording that runs."""
        kind = "stop_recording" if self.status is not None else "start_recording"
        self.outbox.put(action=(kind, {}))

    def show(self, status: dict[str, Any] | None) -> None:
        """Telemetry's `recording`: the one running, or None."""
        if time.monotonic() - self._answered < SETTLE:  # it may predate the answer
            return
        self.status = status
        self._draw()

    def done(self, kind: str, reply: dict[str, Any]) -> None:
        """The robot's answer to a start or stop: its `recording`, or {"error": refusal}."""
        self._answered = time.monotonic()
        if "path" not in reply:
            self.error = reply.get("error")
        elif kind == "start_recording":
            self.status, self.error = reply, None
        else:
            self.status, self.last, self.error = None, reply, None
        self._draw()

    def _draw(self) -> None:
        label = "Stop recording" if self.status is not None else "Record"
        if self.button.label != label:
            self.button.label = label
            self.button.icon = (
                viser.Icon.PLAYER_STOP if self.status is not None else viser.Icon.PLAYER_RECORD
            )
            # Dark while it runs: not another red Stop beside the Drive tab's "Stop walking".
            self.button.color = "dark" if self.status is not None else "red"
        text = recording_text(self.status, self.last, self.error)
        if self.text.content != text:
            self.text.content = text
