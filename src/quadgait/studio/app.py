"""What is the studio? The paper's gait designer (Fig. 4) and 3D view (Fig. 5), as one web page.

`Studio` is a viser web app and a client of a robot (simulated or real) over the TCP protocol
(`quadgait.link`). Every control sends its change to the robot at once; the robot validates
it, applies it at its next 8 ms frame and keeps its last valid gait if it refuses; the page
then shows what the robot really has — its reply, its telemetry — never what was merely asked.

The parts: `Session` (the connection, its threads, reconnection), `ControlPanel` (the Gait,
Drive and View tabs), `RecordButton` (the robot's recording), `Scene` (the 3D view),
`FigurePanel` (the paper's figures), `LivePlots` (what the robot measures) and
`KinematicPreview` (the engine alone, no physics). `Studio` wires them: the session's reports
go to the page, the page's wishes to the session.

Given a `ReplaySession` instead (`quadgait replay run.mcap`), the same page shows a recording:
the session plays it back as telemetry, the controls show the gait in force read only, and a
`Timeline` (the scrubber) takes the Record button's place at the top of the controls.
"""

from __future__ import annotations

import contextlib
import io
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import viser

from quadgait import robots
from quadgait.gait import Gait
from quadgait.link.protocol import DEFAULT_PORT, is_loopback
from quadgait.studio.controls import refusal_text, with_limits
from quadgait.studio.figure_panel import FigurePanel
from quadgait.studio.gate import Gate, check_secret, new_secret
from quadgait.studio.kinematic import KinematicPreview
from quadgait.studio.live import LiveData, LivePlots
from quadgait.studio.motions import MotionsTab
from quadgait.studio.panel import ControlPanel
from quadgait.studio.recording import RecordButton
from quadgait.studio.replay import ReplaySession
from quadgait.studio.scene import Scene, check_light
from quadgait.studio.servo_calibration import LIFT, ServosTab
from quadgait.studio.session import TELEMETRY_RATE, Refusal, Session
from quadgait.studio.timeline import Timeline

PERIODS = {"status": 0.5, "live": 0.25, "timing": 0.25}
"""Seconds between refreshes of the slower parts of the page."""
FIGURES_WIDTH = 420
"""px: the figures' panel, at the left edge."""
CONTROLS_WIDTH = 384
"""px: the controls' panel, at the right edge: viser's "large" control width (24 em), room for
its five tabs on one row. Docked without a width, viser laid it out 388 px wide in eight of nine
pages opened at 1600×1000, and once 324 px (the Servos tab on a row of its own; not reproduced
since): the width is said here rather than left to the dock's layout."""
READ_ONLY = (
    "**A recording, read only**: these controls show the gait in force at the time shown; "
    "no robot runs."
)


class Studio:
    """The studio for the robot at `robot_host:robot_port`, served on http://host:port.

    `model` is the robot's file (name or path) when it is not one quadgait ships. `session`:
    one to use instead of connecting (a `ReplaySession` shows a recording). `secret`: what the
    page asks of a browser (`quadgait.studio.gate`); by default a new one when `host` is beyond
    loopback (then `url` carries it), and none on loopback. `light`: how the 3D view is lit,
    one of `scene.LIGHTS` ("plain" for a browser without a GPU).
    """

    def __init__(
        self,
        robot_host: str = "127.0.0.1",
        robot_port: int = DEFAULT_PORT,
        host: str = "127.0.0.1",
        port: int = 8080,
        token: str | None = None,
        model: str | None = None,
        session: Session | ReplaySession | None = None,
        secret: str | None = None,
        light: str = "full",
    ) -> None:
        check_light(light)  # before anything starts
        if secret is None and not is_loopback(host):
            secret = new_secret()
        self.secret = None if secret is None else check_secret(secret)
        self.session = session = session or Session(robot_host, robot_port, token)
        self.replay = session if isinstance(session, ReplaySession) else None
        robot_name = session.info["robot"]
        # The robot's file: given (a name or a path), or the shipped one the robot names.
        self.robot = robots.load(model or robot_name)
        if self.robot.name != robot_name:
            session.close()
            raise ValueError(
                f"the robot at {robot_host}:{robot_port} is {robot_name!r}, "
                f"but the robot file given is {self.robot.name!r}"
            )
        self.robot = with_limits(self.robot, session.info.get("limits"))  # the robot's ranges
        self._last: dict[str, float] = dict.fromkeys(PERIODS, 0.0)
        self._command_shown = (0.0, 0.0, 0.0)  # a replay's, on the Drive sliders
        # With a secret, viser serves on this machine only, behind the gate that asks for it.
        page_host, page_port = (host, port) if self.secret is None else ("127.0.0.1", 0)
        # viser prints its address whatever `verbose` says: behind the gate, not the one to open.
        with contextlib.redirect_stdout(io.StringIO()) if self.secret else contextlib.nullcontext():
            self.server = viser.ViserServer(
                host=page_host, port=page_port, label="quadgait studio", verbose=False
            )
        if page_port != 0 and self.server.get_port() != page_port:  # viser took the next one
            self.server.stop()
            session.close()
            raise OSError(
                f"port {port} is in use (another studio?): stop what uses it, or give the "
                "studio another with --port"
            )
        self.gate = None
        if self.secret is not None:
            try:
                self.gate = Gate(host, port, self.server.get_port(), self.secret)
            except BaseException:
                self.server.stop()
                session.close()
                raise
        self.host, self.port = host, self.gate.port if self.gate else self.server.get_port()
        self.live = LiveData(self.robot)
        self.live.fit_to_period(session.gait.period)
        self.scene = Scene(self.server, self.robot, TELEMETRY_RATE, light)
        self.preview = KinematicPreview(
            self.robot, lambda: session.command, self._show_preview, TELEMETRY_RATE
        )
        self._build_gui()
        session.on_gait = self._on_gait
        session.on_rejection = self._on_rejection
        session.on_telemetry = self._on_telemetry
        session.on_step_limits = lambda _: self.figures.request()
        session.on_gait_names = self.panel.set_gait_names
        session.on_connection = lambda _: self._show_status()
        session.on_done = self._on_done
        session.on_notice = self._notify
        if self.replay is not None:
            self.replay.on_seek = self._on_seek
            self.replay.on_playback = self.timeline.show
        self.server.on_client_connect(self._on_page_opened)
        session.start()
        self.figures.request()

    @property
    def url(self) -> str:
        """The page's address; with a secret, carrying it (`?secret=...`)."""
        return self.gate.url if self.gate is not None else f"http://{self.host}:{self.port}"

    def drive(self, vx: float = 0.0, vy: float = 0.0, wz: float = 0.0) -> None:
        """Send the robot this walk command (m/s, m/s, rad/s), as the Drive sliders do."""
        self.panel.drive_to(vx, vy, wz)

    def close(self) -> None:
        self.session.close()
        self.preview.close()
        self.figures.close()
        if self.gate is not None:
            self.gate.close()
        self.server.stop()

    # -- the page --------------------------------------------------------------------------------

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(
            control_width="large", show_share_button=False, brand_color=(224, 123, 36)
        )
        # The browser tab's title: viser's page says "Viser"; React moves a <title> into <head>.
        gui.add_markdown(f"<title>quadgait studio — {self.robot.title}</title>")
        session = self.session
        self.timeline = Timeline(gui, self.replay) if self.replay is not None else None
        self.status = gui.add_markdown("connecting…")
        self.message = gui.add_markdown("")
        self.panel = ControlPanel(
            gui,
            self.robot,
            session.gait,
            session.gait_names(),
            session.outbox,
            self.scene,
            drive=self._drive,
            preview=self._set_preview,
            notify=self._notify,
            read_only=READ_ONLY if self.replay is not None else None,
        )
        self.recording = None
        if self.replay is None:
            with self.panel.drive_tab, gui.add_folder("Record"):
                self.recording = RecordButton(gui, session.outbox)
        with self.panel.tabs.add_tab("Motions", viser.Icon.STRETCHING):
            self.motions = MotionsTab(
                gui,
                self.robot,
                session.motion_names() or [],
                session.outbox,
                joints_now=lambda: session.state.get("joints"),
                notify=self._notify,
                read_only=self.replay is not None,
                scene=self.server.scene,
                draw=self.scene.view.show,
                where=lambda: session.state.get("torso"),
                on_switch=self._show_status,
            )
        with self.panel.tabs.add_tab("Servos", viser.Icon.ADJUSTMENTS):
            live = self.replay is None
            self.servos = ServosTab(
                gui,
                self.server.scene,
                self.scene.view,
                client=lambda: session.client if live else None,
                available=live and bool(session.info.get("servo_calibration")),
                on_change=self._show_status,
            )
        # Both panels docked, one at each edge: the 3D view is the space between them, so no
        # panel covers the robot at any window size (the camera aims at its middle).
        gui.main_panel.dock_right()
        gui.main_panel.set_width(CONTROLS_WIDTH)
        side = gui.add_panel()
        self.figures = FigurePanel(
            gui,
            side,
            self.robot,
            self.scene.regions,
            lambda: (session.gait, session.command, session.settled_step_limits()),
        )
        with side.add_tab("Live", viser.Icon.ACTIVITY):
            self.live_plots = LivePlots(gui, self.live)
        side.dock_left()
        side.set_width(FIGURES_WIDTH)

    def _drafting(self) -> bool:
        """Whether the 3D robot shows the motion being designed (not the robot)."""
        view = getattr(self, "motions", None) and self.motions.view
        return bool(view and view.on)

    def _show_preview(self, torso: np.ndarray, joints: np.ndarray) -> None:
        if not self._drafting():
            self.scene.show(torso, joints)

    def _drive(self, vx: float, vy: float, wz: float) -> None:
        self.session.set_command(vx, vy, wz)
        self.figures.request()

    def _set_preview(self, on: bool) -> None:
        self.preview.switch(on, self.session.gait)
        self.scene.traces.clear()
        self._show_status()

    # -- what the session reports ----------------------------------------------------------------

    def _on_gait(self, gait: Gait, changed: bool) -> None:
        self.live.fit_to_period(gait.period)
        self.panel.show(gait)
        self.preview.set_gait(gait)
        if changed:
            self.figures.request()
        self._show_status()

    def _on_rejection(self, refusal: Refusal) -> None:
        wait = self.panel.editing()
        if wait > 0:  # a person is still typing (or dragging): answer once they have stopped
            later = threading.Timer(wait + 0.05, self._on_rejection, args=(refusal,))
            later.daemon = True
            later.start()
            return
        if self.session.refusal is not refusal:  # a later change passed, or its refusal answers
            return
        self.panel.show(self.session.gait)  # back to what the robot really has
        self._notify(
            "The robot refused the change",
            self._refusal_text(refusal),  # the robot's reason once, in the page's units
            "red",
            10.0,
        )
        self._show_status()

    def _on_page_opened(self, client: viser.ClientHandle) -> None:
        """A page opened: an earlier refusal belongs to an earlier change, not to this page."""
        self.session.refusal = None
        self._show_status()

    def _on_done(self, kind: str, argument: Any) -> None:
        if kind == "save":
            self.panel.set_gait_names(self.session.gait_names())
            self._show_status()  # no longer modified
        elif kind == "reset":
            self.live.clear()
            self.scene.traces.clear()
            self.scene.paths.clear()
        elif kind in ("start_recording", "stop_recording") and self.recording is not None:
            self.recording.done(kind, argument)

    def _on_telemetry(self, message: dict[str, Any]) -> None:
        now = time.monotonic()
        self.live.add(message)
        torso = message.get("torso")
        joints = message.get("joints")
        if not self._drafting() and not self.preview.on and joints is not None:
            if torso is not None and message.get("odometry") is not None:
                self.scene.paths.add(torso, message["odometry"])
            if torso is None:  # a real robot: level, where its odometry says, paws down
                lift = LIFT if message.get("calibrating") else 0.0
                odometry = message.get("odometry")
                torso = self.scene.view.resting_torso(np.asarray(joints), odometry, lift)
            self.scene.show(np.asarray(torso), np.asarray(joints))
        if self._due("live", now):
            self.live_plots.draw()
        if self._due("timing", now) and float(message.get("resting") or 0.0) < 1.0:
            # Standing, the gait clock runs on but no paw lifts: the mark stays where it was.
            self.figures.mark_phase(float(message.get("phase", 0.0)))
        if self._due("status", now):
            self._show_status()
            self.scene.aim_initial_camera(message.get("torso"))
            if self.recording is not None:
                self.recording.show(message.get("recording"))
            self.motions.show(message.get("motion"))
        if self.replay is not None:
            self._show_recorded_command()

    def _show_recorded_command(self) -> None:
        """A replay: the time on the scrubber, the command then on the Drive sliders and in the
        figures."""
        self.timeline.show()
        command = self.replay.command
        if command != self._command_shown:
            self._command_shown = command
            self.panel.show_command(*command)
            self.figures.request()

    def _on_seek(self, history: list[dict[str, Any]]) -> None:
        """The replay jumped: the plots, traces and paths as telemetry would have left them."""
        self.live.clear()
        self.scene.traces.clear()
        self.scene.paths.clear()
        for message in history:
            self.live.add(message)
            torso, joints = np.asarray(message["torso"]), np.asarray(message["joints"])
            self.scene.traces.add(self.scene.view.paws(torso, joints))
            if message.get("odometry") is not None:
                self.scene.paths.add(torso, message["odometry"])
        self.scene.traces.draw()
        self.scene.paths.draw()
        self._last = dict.fromkeys(PERIODS, 0.0)  # the message at the jump redraws everything

    def _due(self, name: str, now: float) -> bool:
        if now - self._last[name] < PERIODS[name]:
            return False
        self._last[name] = now
        return True

    # -- what the page says ----------------------------------------------------------------------

    def _show_status(self) -> None:
        session = self.session
        if self.replay is not None:
            self.status.content = (
                f"**{self.robot.title}**, replayed from `{Path(self.replay.path).name}` · "
                f"gait **{session.gait.name}**{' (modified)' if session.modified else ''}"
            )
            return
        state = session.state
        host, port = session.address
        robot = f"**{self.robot.title}** at `{host}:{port}`"
        if not session.connected:
            condition = "⛔ **disconnected** — reconnecting…"
        elif state.get("fault"):
            condition = f"⛔ **servos limp**: {state['fault']}"
        elif state.get("calibrating"):
            condition = "🔧 **calibrating its servos** (Servos tab): it does not walk"
        elif session.fallen:
            condition = "⚠️ **fallen** — press Reset"
        elif self._drafting():
            condition = "the 3D view shows the motion being designed (Motions tab)"
        elif self.preview.on:
            condition = "kinematic preview (no physics)"
        elif state.get("motion") is not None:
            condition = f"motion **{state['motion'].get('name', '?')}** (Motions tab)"
        elif float(state.get("resting") or 0.0) >= 1.0:
            condition = "standing, ready to walk"  # the walk's clock runs; no paw lifts
        else:
            condition = "walking"
        modified = " (modified)" if session.modified else ""
        lines = [
            f"{robot} · {condition}",
            f"gait **{session.gait.name}**{modified} · frame {state.get('frame', 0)}",
        ]
        applied = state.get("applied")
        if applied is not None:
            scale = state.get("scale", 1.0)
            clipped = f" (scaled ×{scale:.2f} into the step limits)" if state.get("clipped") else ""
            lines.append(
                "applied vx {:.3f} m/s, vy {:.3f} m/s, wz {:.2f} rad/s".format(*applied) + clipped
            )
        odometry = odometry_text(state, self.scene.paths.error())
        if odometry:
            lines.append(odometry)
        if not session.driven and session.connected and not state.get("calibrating"):
            lines.append(
                "**To walk**: click the 3D view and hold **W** (S back, A/D sideways, Q/E "
                "turn; let go to stop), or open the **Drive** tab."
            )
        self.status.content = "  \n".join(lines)
        refusal = session.current_refusal()
        if refusal is not None and self.panel.editing():
            refusal = None  # one made while a person types: said once they stop (_on_rejection)
        self.message.content = f"⚠️ **Rejected:** {self._refusal_text(refusal)}" if refusal else ""

    def _refusal_text(self, refusal: Refusal) -> str:
        """The robot's refusal in the page's words and units (FH in mm, not m)."""
        error = refusal.error
        return refusal_text(self.robot, refusal.asked, error.field, error.message)

    def _notify(self, title: str, body: str, color: str, seconds: float | None = None) -> None:
        for client in self.server.get_clients().values():
            with contextlib.suppress(Exception):
                client.add_notification(title, body, color=color, auto_close_seconds=seconds)


def odometry_text(state: dict[str, Any], error: float | None) -> str:
    """The odometry line of the status block: how far the robot's odometry (orange on the
    floor) is from where its body is (dark), against the distance walked."""
    walked = state.get("walked")
    if error is None or walked is None:
        return ""
    kind = "calibrated" if state.get("calibrated") else "uncalibrated: the command alone"
    share = f" ({100 * error / walked:.1f}% of it)" if walked >= 0.05 else ""
    return (
        f"odometry ({kind}) {1000 * error:.0f} mm from the body after {walked:.2f} m walked{share}"
    )
