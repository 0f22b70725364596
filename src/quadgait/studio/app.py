"""What is the studio? The paper's gait designer (Fig. 4) and 3D view (Fig. 5), as one web page.

`Studio` is a viser web app and a client of a robot (simulated or real) over the TCP protocol
(`quadgait.link`). Every control sends its change to the robot at once; the robot validates
it, applies it at its next 8 ms frame and keeps its last valid gait if it refuses; the page
then shows what the robot really has — its reply, its telemetry — never what was merely asked.

Threads: viser calls the control callbacks from its own threads; they only record the newest
wish (`_Outbox`). One sender thread sends those wishes in order, newest value wins, so a slider
dragged fast costs one request per frame at most. One listener thread reads telemetry (about
30 Hz), moves the 3D robot, and refreshes the live plots; the kinematic preview, when on, runs
its own 8 ms loop. Slow work (step limits for the figures) runs on a worker thread.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser
import yaml

from quadgait import gait as gait_module
from quadgait import plots, robots, walk
from quadgait.gait import Gait, GaitError, StepLimit
from quadgait.link import RobotClient, RobotError
from quadgait.preview import KinematicWalk
from quadgait.stroke import Shape
from quadgait.studio import figures
from quadgait.studio.controls import COMMAND_RANGES, KEY_STEPS, Parameter, parameters
from quadgait.studio.live import LiveData, LivePlots
from quadgait.studio.scene import FollowCamera, PawTraces, RobotView, StepRegions, add_floor

log = logging.getLogger("quadgait.studio")

TELEMETRY_RATE = 30.0
"""Hz of telemetry the studio asks for (the 3D view's frame rate)."""
FIGURE_DELAY = 0.15
"""Seconds a change waits before its figures are drawn (~90 ms of Python with step limits)."""
PERIODS = {"status": 0.5, "live": 0.25, "timing": 0.25, "traces": 0.1, "sync": 2.0}
"""Seconds between refreshes of the slower parts of the page."""


class _Outbox:
    """The newest gait changes and command not yet sent (callbacks put, the sender takes)."""

    def __init__(self) -> None:
        self.condition = threading.Condition()
        self.gait: dict[str, Any] = {}
        self.command: tuple[float, float, float] | None = None
        self.actions: list[tuple[str, Any]] = []  # ("load", name), ("save", name), ("reset", None)

    def pending(self, field: str, default: Any) -> Any:
        """The gait value waiting to be sent for `field`, else `default`."""
        with self.condition:
            return self.gait.get(field, default)

    def put(self, gait: dict | None = None, command=None, action=None) -> None:
        with self.condition:
            if gait:
                self.gait.update(gait)
            if command is not None:
                self.command = command
            if action is not None:
                self.actions.append(action)
            self.condition.notify()

    def take(self, timeout: float) -> tuple[dict, Any, list] | None:
        with self.condition:
            if not (self.gait or self.command is not None or self.actions):
                self.condition.wait(timeout)
            if not (self.gait or self.command is not None or self.actions):
                return None
            taken = (self.gait, self.command, self.actions)
            self.gait, self.command, self.actions = {}, None, []
            return taken


class Studio:
    """The studio for the robot at `robot_host:robot_port`, served on http://host:port.

    `model` is the robot's file (name or path) when it is not one quadgait ships.
    """

    def __init__(
        self,
        robot_host: str = "127.0.0.1",
        robot_port: int = 7710,
        host: str = "127.0.0.1",
        port: int = 8080,
        token: str | None = None,
        model: str | None = None,
    ) -> None:
        self.address = (robot_host, robot_port)
        self.token = token
        self.client: RobotClient | None = self._connect()
        info = self.client.info
        # The robot's file: given (a name or a path), or the shipped one the robot names.
        self.robot = robots.load(model or info["robot"])
        if self.robot.name != info["robot"]:
            self.client.close()
            raise ValueError(
                f"the robot at {robot_host}:{robot_port} is {info['robot']!r}, "
                f"but the robot file given is {self.robot.name!r}"
            )
        self.gait = Gait.model_validate(info["gait"])
        self.command = (0.0, 0.0, 0.0)
        self.state: dict[str, Any] = {}
        self.fallen = False
        self.connected = True
        self.rejection = ""
        # The gait the figures were last drawn for, its arrays and step limits.
        self._drawn: tuple[Gait, walk.GaitArrays, walk.StepLimits] | None = None
        self._closing = threading.Event()
        self._outbox = _Outbox()
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="studio-figures")
        self._figures_due = threading.Event()
        self._last: dict[str, float] = dict.fromkeys(PERIODS, 0.0)
        self._preview: KinematicWalk | None = None
        self._preview_lock = threading.Lock()
        self._shown_name = self.gait.name

        self.server = viser.ViserServer(
            host=host, port=port, label="quadgait studio", verbose=False
        )
        self.host, self.port = host, self.server.get_port()
        self.live = LiveData(self.robot)
        self.live.fit_to_period(self.gait.period)
        self._build_scene()
        self._build_gui()
        self._sync_controls(self.gait)
        self._threads = [
            threading.Thread(target=self._send_loop, name="studio-sender", daemon=True),
            threading.Thread(target=self._listen_loop, name="studio-listener", daemon=True),
            threading.Thread(target=self._preview_loop, name="studio-preview", daemon=True),
        ]
        for thread in self._threads:
            thread.start()
        self._request_figures()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def close(self) -> None:
        self._closing.set()
        with self._outbox.condition:
            self._outbox.condition.notify_all()
        for thread in self._threads:
            thread.join(timeout=3.0)
        self._worker.shutdown(wait=False, cancel_futures=True)
        if self.client is not None:
            self.client.close()
        self.server.stop()

    # -- the robot connection ------------------------------------------------------------------

    def _connect(self) -> RobotClient:
        host, port = self.address
        try:
            client = RobotClient(host, port, token=self.token, name="studio")
        except OSError as error:
            raise ConnectionError(
                f"cannot reach the robot at {host}:{port} ({error}); start one with "
                f"`quadgait robot`, or leave out --robot to let the studio start a simulated one"
            ) from None
        client.subscribe(TELEMETRY_RATE)
        return client

    def _lost(self, reason: str) -> None:
        if not self.connected:
            return
        self.connected = False
        log.warning("robot connection lost: %s", reason)
        self._notify(
            "Robot disconnected",
            f"The connection to the robot at {self.address[0]}:{self.address[1]} was lost "
            f"({reason}). The studio keeps trying to reconnect.",
            "red",
        )
        self._show_status()

    def _reconnect(self) -> bool:
        try:
            client = self._connect()
        except (OSError, TimeoutError, RobotError):  # not back yet, or not answering properly
            return False
        old, self.client = self.client, client
        if old is not None:
            old.close()
        self.connected = True
        self._accepted(Gait.model_validate(client.info["gait"]))
        self._notify("Robot connected", "The robot is back; its gait is shown.", "green", 4.0)
        self._show_status()
        return True

    # -- sending changes -------------------------------------------------------------------------

    def _send_loop(self) -> None:
        while not self._closing.is_set():
            taken = self._outbox.take(timeout=0.5)
            if taken is None or self.client is None:
                continue
            changes, command, actions = taken
            try:
                for kind, argument in actions:
                    self._act(kind, argument)
                if changes:
                    self._send_gait(changes)
                if command is not None:
                    self.client.set_command(*command)
            except (ConnectionError, TimeoutError, OSError) as error:
                self._lost(str(error))
            except Exception as error:  # e.g. a value JSON cannot carry: say so, keep sending
                log.exception("could not send %s", taken)
                self._notify("Not sent", f"{type(error).__name__}: {error}", "red", 10.0)

    def _send_gait(self, changes: dict[str, Any]) -> None:
        try:
            result = self.client.set_gait(**changes)
        except RobotError as error:
            self._rejected(error)
            return
        self._accepted(Gait.model_validate(result["gait"]))

    def _act(self, kind: str, argument: Any) -> None:
        client = self.client
        try:
            if kind == "load":
                self._accepted(Gait.model_validate(client.load_gait(argument)["gait"]))
            elif kind == "save":
                client.save_gait(argument)
                self._refresh_gait_names()
                self._notify(
                    "Gait saved", f"The robot keeps this gait as {argument!r}.", "green", 4
                )
            elif kind == "reset":
                client.reset()
                self.fallen = False
                self.live.clear()
                self.traces.clear()
        except RobotError as error:
            self._rejected(error)

    def _accepted(self, gait: Gait) -> None:
        changed = gait != self.gait
        self.gait = gait
        self.rejection = ""
        self.live.fit_to_period(gait.period)
        self._sync_controls(gait)
        with self._preview_lock:
            if self._preview is not None:
                self._preview.engine.set_gait(gait)
        if changed:
            self._request_figures()
        self._show_status()

    def _rejected(self, error: RobotError) -> None:
        field = f" ({error.field})" if error.field else ""
        self.rejection = f"{error.message}{field}"
        self._notify(f"The robot refused the change{field}", error.message, "red", 10.0)
        self._sync_controls(self.gait)  # back to what the robot really has
        self._show_status()

    # -- telemetry -------------------------------------------------------------------------------

    def _listen_loop(self) -> None:
        while not self._closing.is_set():
            client = self.client
            if client is None or not client.connected:
                self._lost("the robot closed the connection")
                if not self._reconnect():
                    self._closing.wait(1.0)
                continue
            for message in client.telemetry(timeout=1.0):
                try:
                    self._on_telemetry(message)
                except Exception:  # one bad refresh must not end the page's updates
                    log.exception("could not show telemetry frame %s", message.get("frame"))
                if self._closing.is_set():
                    return
            self._periodic_sync(time.monotonic())

    def _on_telemetry(self, message: dict[str, Any]) -> None:
        self.state = message
        now = time.monotonic()
        if not message.get("fallen"):
            self.fallen = False  # stood up again (a reset from here or from anyone)
        elif not self.fallen:
            self.fallen = True
            self._notify(
                "The robot fell",
                "It lies on the floor and stopped stepping. Press Reset to stand it up.",
                "orange",
            )
        self.live.add(message)
        if self._preview is None and message.get("torso") is not None:
            self._show_pose(np.asarray(message["torso"]), np.asarray(message["joints"]))
        if self._due("live", now):
            self.live_plots.draw()
        if self._due("timing", now):
            phase = float(message.get("phase", 0.0))
            self.timing_plot.figure = figures.mark_phase(self._timing_figure, phase)
        if self._due("status", now):
            self._show_status()
            self._aim_initial_camera()
        self._periodic_sync(now)

    def _periodic_sync(self, now: float) -> None:
        """Follow gait changes made by anyone else (another studio, a script)."""
        if not self._due("sync", now) or self.client is None or not self.connected:
            return
        with contextlib.suppress(RobotError, ConnectionError, TimeoutError, OSError):
            gait = Gait.model_validate(self.client.get_state()["gait_parameters"])
            if gait != self.gait:
                self._accepted(gait)

    def _due(self, name: str, now: float) -> bool:
        if now - self._last[name] < PERIODS[name]:
            return False
        self._last[name] = now
        return True

    def _show_pose(self, torso: np.ndarray, joints: np.ndarray) -> None:
        paws = self.view.show(torso, joints)
        if self.show_traces.value:
            self.traces.add(paws)
            if self._due("traces", time.monotonic()):
                self.traces.draw()
        self.regions.follow(torso)
        self.camera.follow(torso[:3])

    # -- the kinematic preview -------------------------------------------------------------------

    def _preview_loop(self) -> None:
        """The kinematic preview in real time: one engine frame per frame period."""
        drawn = deadline = 0.0
        while not self._closing.is_set():
            with self._preview_lock:
                preview = self._preview
                if preview is not None:
                    preview.step(self.command)
                    pose = preview.pose()
                    frame = preview.engine.frame
            if preview is None:
                self._closing.wait(0.1)
                deadline = 0.0
                continue
            now = time.monotonic()
            if now - drawn >= 1.0 / TELEMETRY_RATE:
                drawn = now
                self._show_pose(*pose)
            deadline = max(deadline + frame, now)  # no catching up after a stall
            pause = deadline - time.monotonic()
            if pause > 0:
                time.sleep(pause)

    def _set_preview(self, on: bool) -> None:
        with self._preview_lock:
            self._preview = KinematicWalk(self.robot, self.gait) if on else None
        self.traces.clear()
        self._show_status()

    # -- the page --------------------------------------------------------------------------------

    def _build_scene(self) -> None:
        server = self.server
        add_floor(server)
        self.view = RobotView(server, self.robot)
        self.traces = PawTraces(server, TELEMETRY_RATE)
        self.regions = StepRegions(server)
        self.camera = FollowCamera(server)
        self._aim_initial_camera()

    def _aim_initial_camera(self) -> None:
        """Where a new page (and viser's Reset View) looks from: behind the robot's left."""
        x, y = (self.state.get("torso") or (0.0, 0.0))[:2]
        camera = self.server.initial_camera
        z = 0.5 * self.robot.gait_limits.height[1]
        camera.position = np.array([x, y, z]) + FollowCamera.OFFSET
        camera.look_at = (x, y, z)

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(
            control_width="large", show_share_button=False, brand_color=(224, 123, 36)
        )
        self.status = gui.add_markdown("connecting…")
        self.message = gui.add_markdown("")
        tabs = gui.add_tab_group()
        with tabs.add_tab("Gait", viser.Icon.WALK):
            self._build_gait_controls(gui)
        with tabs.add_tab("Drive", viser.Icon.STEERING_WHEEL):
            self._build_drive_controls(gui)
        with tabs.add_tab("View", viser.Icon.EYE):
            self._build_view_controls(gui)
        panel = gui.add_panel()
        with panel.add_tab("Figures", viser.Icon.CHART_LINE):
            # viser's aspect is height / width here (the figure's own height is ignored).
            self._timing_figure = figures.timing(self.gait)
            self.timing_plot = gui.add_plotly(self._timing_figure, aspect=0.65)
            self.stroke_plot = gui.add_plotly(go.Figure(), aspect=0.75)
            self.steps_plot = gui.add_plotly(go.Figure(), aspect=0.8)
        with panel.add_tab("Live", viser.Icon.ACTIVITY):
            self.live_plots = LivePlots(gui, self.live)
        panel.dock_left()
        panel.set_width(460)

    def _build_gait_controls(self, gui) -> None:
        self.sliders: dict[Parameter, viser.GuiInputHandle] = {}
        names = [*gait_module.PRESET_NAMES]
        self.preset = gui.add_dropdown(
            "gait",
            options=names,
            initial_value=names[0],
            hint="presets and gaits saved on the robot",
        )
        self._refresh_gait_names()

        @self.preset.on_update
        def _(event) -> None:
            if event.client is not None:
                self._outbox.put(action=("load", self.preset.value))

        self.stroke_shape = gui.add_dropdown(
            "stroke shape",
            options=[shape.value for shape in Shape],
            initial_value=self.gait.stroke.value,
            hint="the swing's path (Fig. 2); the swing rise, fall and lead shape the trapezoid",
        )
        self.stroke_shape.on_update(self._choice_callback("stroke", self.stroke_shape))

        for parameter in parameters(self.robot):
            slider = gui.add_slider(
                parameter.label,
                min=parameter.low,
                max=parameter.high,
                step=parameter.step,
                initial_value=min(max(parameter.shown(self.gait), parameter.low), parameter.high),
                hint=parameter.hint,
            )
            self.sliders[parameter] = slider
            slider.on_update(self._slider_callback(parameter))
        self.step_limit = gui.add_dropdown(
            "step limit",
            options=[limit.value for limit in StepLimit],
            initial_value=self.gait.step_limit.value,
            hint="what bounds a step: joint_speed (no joint faster than its recommended speed "
            "on the designed path) or reach (reach and joint ranges alone, the paper's maximum "
            "step)",
        )
        self.step_limit.on_update(self._choice_callback("step_limit", self.step_limit))

        with gui.add_folder("Files"):
            self.gait_name = gui.add_text("name", initial_value=self.gait.name)
            save = gui.add_button("Save on the robot", icon=viser.Icon.DEVICE_FLOPPY)
            download = gui.add_button("Download gait file", icon=viser.Icon.DOWNLOAD)
            upload = gui.add_upload_button(
                "Load gait file", icon=viser.Icon.UPLOAD, mime_type=".yaml,.yml"
            )

        @save.on_click
        def _(event) -> None:
            self._outbox.put(action=("save", self.gait_name.value.strip()))

        @download.on_click
        def _(event) -> None:
            name = self.gait_name.value.strip() or self.gait.name
            gait = self.gait.replace(name=name)
            event.client.send_file_download(
                f"{name}.yaml", gait.to_yaml().encode(), save_immediately=True
            )

        @upload.on_upload
        def _(event) -> None:
            file = upload.value
            try:
                data = yaml.safe_load(file.content.decode("utf-8"))
                loaded = gait_module.parse(data, self.robot)
            except (yaml.YAMLError, UnicodeDecodeError, GaitError) as error:
                self._notify(f"{file.name} is not a gait file", str(error), "red", 10.0)
                return
            fields = loaded.model_dump(mode="json", exclude={"expected_feasible"})
            self._outbox.put(gait=fields)

    def _choice_callback(self, field: str, dropdown: viser.GuiDropdownHandle):
        def callback(event) -> None:
            if event.client is not None:  # None: set by the studio, to show the robot's value
                self._outbox.put(gait={field: dropdown.value})

        return callback

    def _slider_callback(self, parameter: Parameter):
        def callback(event) -> None:
            if event.client is None:  # set by the studio itself, to show the robot's value
                return
            value = self.sliders[parameter].value / parameter.scale
            if parameter.coordinate is None:
                self._outbox.put(gait={parameter.field: value})
                return
            # The other coordinate as the robot has it (a slider may show it clipped).
            foot = list(self._outbox.pending(parameter.field, getattr(self.gait, parameter.field)))
            foot[parameter.coordinate] = value
            self._outbox.put(gait={parameter.field: foot})

        return callback

    def _build_drive_controls(self, gui) -> None:
        self.drive: dict[str, viser.GuiInputHandle] = {}
        labels = {"vx": "vx forward m/s", "vy": "vy left m/s", "wz": "wz turn left rad/s"}
        for axis, (low, high, step) in COMMAND_RANGES.items():
            slider = gui.add_slider(labels[axis], min=low, max=high, step=step, initial_value=0.0)
            slider.on_update(self._drive_callback)
            self.drive[axis] = slider
        stop = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP, color="red", hint="space")
        reset = gui.add_button("Reset after a fall", icon=viser.Icon.REFRESH, hint="R")
        gui.add_markdown(
            "**Keys**: W/S or Shift+↑/↓ forward/back, A/D or Shift+←/→ sideways, Q/E turn, "
            "space stop, "
            "R reset. The robot scales a command into its step limits; the Live tab shows what "
            "it applied and what it really walks."
        )
        stop.on_click(lambda _: self._drive_to(0.0, 0.0, 0.0))
        reset.on_click(lambda _: self._outbox.put(action=("reset", None)))
        # Plain arrows belong to a focused slider (they step it); driving takes Shift+arrows.
        keys = {
            ("W", None): ("vx", 1),
            ("arrowup", "shift"): ("vx", 1),
            ("S", None): ("vx", -1),
            ("arrowdown", "shift"): ("vx", -1),
            ("A", None): ("vy", 1),
            ("arrowleft", "shift"): ("vy", 1),
            ("D", None): ("vy", -1),
            ("arrowright", "shift"): ("vy", -1),
            ("Q", None): ("wz", 1),
            ("E", None): ("wz", -1),
        }
        for (key, modifier), (axis, sign) in keys.items():
            name = f"{modifier}+{key}" if modifier else key
            command = gui.add_command(
                f"drive: {'+' if sign > 0 else '−'}{axis}",
                hotkey=key,
                modifier=modifier,
                description=f"key {name}",
            )
            command.on_trigger(lambda _, axis=axis, sign=sign: self._nudge(axis, sign))
        gui.add_command("drive: stop", hotkey="space").on_trigger(
            lambda _: self._drive_to(0.0, 0.0, 0.0)
        )
        gui.add_command("reset after a fall", hotkey="R").on_trigger(
            lambda _: self._outbox.put(action=("reset", None))
        )

    def _drive_callback(self, event) -> None:
        if event.client is not None:
            self._drive_to(*(self.drive[axis].value for axis in COMMAND_RANGES))

    def _nudge(self, axis: str, sign: int) -> None:
        values = {name: self.drive[name].value for name in COMMAND_RANGES}
        low, high, _ = COMMAND_RANGES[axis]
        values[axis] = float(np.clip(round(values[axis] + sign * KEY_STEPS[axis], 4), low, high))
        self._drive_to(*values.values())

    def drive(self, vx: float = 0.0, vy: float = 0.0, wz: float = 0.0) -> None:
        """Send the robot this walk command (m/s, m/s, rad/s), as the Drive sliders do."""
        self._drive_to(vx, vy, wz)

    def _drive_to(self, vx: float, vy: float, wz: float) -> None:
        for axis, value in zip(COMMAND_RANGES, (vx, vy, wz), strict=True):
            self.drive[axis].value = value
        self.command = (float(vx), float(vy), float(wz))
        self._outbox.put(command=self.command)
        self._request_figures()

    def _build_view_controls(self, gui) -> None:
        follow = gui.add_checkbox("camera follows the body", initial_value=True)
        self.show_traces = gui.add_checkbox("paw traces", initial_value=True)
        regions = gui.add_checkbox("step-limit regions", initial_value=True)
        preview = gui.add_checkbox(
            "kinematic preview (no physics)",
            initial_value=False,
            hint="show the motion engine's targets on the commanded path, without the simulation",
        )

        @follow.on_update
        def _(_) -> None:
            self.camera.enabled = follow.value

        @self.show_traces.on_update
        def _(_) -> None:
            self.traces.clear()

        @regions.on_update
        def _(_) -> None:
            self.regions.visible = regions.value

        @preview.on_update
        def _(_) -> None:
            self._set_preview(preview.value)

    # -- figures ---------------------------------------------------------------------------------

    def _request_figures(self) -> None:
        """Redraw the stroke and step figures soon (coalesced: at most one redraw queued)."""
        if self._figures_due.is_set():
            return
        self._figures_due.set()
        self._worker.submit(self._draw_figures)

    def _draw_figures(self) -> None:
        # A slider dragged sends a run of changes: draw once it rests (the wait coalesces them).
        self._closing.wait(FIGURE_DELAY)
        self._figures_due.clear()
        try:
            gait, command = self.gait, np.array(self.command)
            if self._drawn is None or self._drawn[0] != gait:  # a new gait, not just a command
                arrays = walk.GaitArrays.of(self.robot, [gait])
                self._drawn = (gait, arrays, walk.step_limits(self.robot, arrays, directions=72))
                self._timing_figure = figures.timing(gait)
            _, arrays, limits = self._drawn
            vectors, commanded = None, None
            if np.any(command):  # the engine's own path for this command (a few tens of ms)
                vectors = plots.scaled_strokes(arrays, limits, command)[0]
                commanded = plots.commanded_stroke(self.robot, gait, command)
            self.stroke_plot.figure = figures.stroke(
                gait, self.robot, vectors, limits=limits, commanded=commanded
            )
            self.steps_plot.figure = figures.steps(gait, self.robot, limits, command, commanded)
            self.regions.set_outlines(plots.step_outlines(arrays, limits) / 1000.0)
        except Exception:  # a figure must never take the studio down
            log.exception("could not draw the figures")

    # -- what the page says ----------------------------------------------------------------------

    def _sync_controls(self, gait: Gait) -> None:
        """Show the robot's gait on every control (without sending anything back)."""
        for parameter, slider in self.sliders.items():
            slider.value = min(max(parameter.shown(gait), parameter.low), parameter.high)
        self.stroke_shape.value = gait.stroke.value
        self.step_limit.value = gait.step_limit.value
        if gait.name in self.preset.options:
            self.preset.value = gait.name
        if self.gait_name.value.strip() in ("", self._shown_name):  # the user typed none
            self.gait_name.value = self._shown_name = gait.name

    def _refresh_gait_names(self) -> None:
        if self.client is None:
            return
        with contextlib.suppress(RobotError, ConnectionError, TimeoutError, OSError):
            names = self.client.list_gaits()
            options = list(
                dict.fromkeys([*gait_module.PRESET_NAMES, *names["shipped"], *names["saved"]])
            )
            self.preset.options = options

    def _show_status(self) -> None:
        state = self.state
        robot = f"**{self.robot.title}** at `{self.address[0]}:{self.address[1]}`"
        if not self.connected:
            condition = "⛔ **disconnected** — reconnecting…"
        elif self.fallen:
            condition = "⚠️ **fallen** — press Reset"
        elif self._preview is not None:
            condition = "kinematic preview (no physics)"
        else:
            condition = "walking"
        lines = [
            f"{robot} · {condition}",
            f"gait **{self.gait.name}** · frame {state.get('frame', 0)}",
        ]
        applied = state.get("applied")
        if applied is not None:
            scale = state.get("scale", 1.0)
            clipped = f" (scaled ×{scale:.2f} into the step limits)" if state.get("clipped") else ""
            lines.append(
                "applied vx {:.3f} m/s, vy {:.3f} m/s, wz {:.2f} rad/s".format(*applied) + clipped
            )
        self.status.content = "  \n".join(lines)
        self.message.content = f"⚠️ **Rejected:** {self.rejection}" if self.rejection else ""

    def _notify(self, title: str, body: str, color: str, seconds: float | None = None) -> None:
        for client in self.server.get_clients().values():
            with contextlib.suppress(Exception):
                client.add_notification(title, body, color=color, auto_close_seconds=seconds)
