"""Which controls does the studio offer, and what does each send? The Gait, Drive and View tabs.

`ControlPanel` builds the tabs from `controls` (which parameters, in which units and ranges)
and `show`s a gait on them: always the robot's, never merely what was asked, and never clipped
to a slider (a slider widens to show a value beyond it). A control moved by a person puts its
change into the session's outbox (`Outbox`); a value the studio sets itself, to show the
robot's, is not sent back (viser gives such an event no client). The gait dropdown offers the
gaits this robot can walk; the others are listed, with the robot's reason, under it.

The Drive sliders are read and written under one lock: viser runs each callback on its own
thread, and a callback that read the sliders before a newer change must not send (or show)
its older values after it.

viser's number boxes send every keystroke: typing 150 into FH sends 1, then 15, then 150. The
robot answers each; `editing` says how long until the gait controls have rested `EDITING` s,
so that the page answers a refused change (setting the controls back, a notification) once the
person has stopped typing, not into the box they type in.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
import yaml

from quadgait import gait as gait_module
from quadgait.gait import Gait, GaitError, StepLimit
from quadgait.robots import Robot
from quadgait.stroke import Shape
from quadgait.studio.controls import COMMAND_RANGES, Parameter, in_page_words, parameters
from quadgait.studio.keys import KEYS, HeldKeys, Key, let_go_hotkey, send_let_go_script
from quadgait.studio.scene import LIGHTS, Scene
from quadgait.studio.session import Outbox


class ControlPanel:
    """The Gait, Drive and View tabs of `gui`, for `robot`, first showing `gait`.

    `gait_names` are the robot's gaits (`Session.gait_names`) for the gait dropdown.

    `drive(vx, vy, wz)` is called with each new walk command, `preview(on)` when the kinematic
    preview is switched, `notify(title, body, colour, seconds)` to tell the person something.

    `read_only` (a note, for a recording replayed): every control only shows, none sends, the
    note says why at the top of the Gait tab, and the drive keys are not taken. `drive_tab` is
    the Drive tab, for what the studio adds there (the Record button).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        robot: Robot,
        gait: Gait,
        gait_names: dict[str, list[str]] | None,
        outbox: Outbox,
        scene: Scene,
        drive: Callable[[float, float, float], None],
        preview: Callable[[bool], None],
        notify: Callable[..., None],
        read_only: str | None = None,
    ) -> None:
        self.robot, self.gait, self.outbox, self.scene = robot, gait, outbox, scene
        self.read_only = read_only is not None
        self._drive, self._preview, self._notify = drive, preview, notify
        self._shown_name = gait.name
        self.last_edit = -math.inf  # time.monotonic() of a person's last gait-control change
        self._driving = threading.RLock()  # the Drive sliders and the command sent from them
        self.held = HeldKeys()  # the drive keys down now (under `_driving`)
        self.tabs = tabs = gui.add_tab_group()
        with tabs.add_tab("Gait", viser.Icon.WALK):
            if read_only is not None:
                gui.add_markdown(read_only)
            self._build_gait_controls(gui, gait_names)
            self._build_files(gui)
        with tabs.add_tab("Drive", viser.Icon.STEERING_WHEEL) as self.drive_tab:
            self._build_drive_controls(gui)
        with tabs.add_tab("View", viser.Icon.EYE):
            self._build_view_controls(gui)
        self.show(gait)
        if self.read_only:
            for control in self._sending():
                control.disabled = True

    def _sending(self) -> list:
        """The controls that send something to the robot (disabled on a recording)."""
        return [
            *self.sliders.values(),
            self.preset,
            self.stroke_shape,
            self.step_limit,
            self.gait_name,
            self.save_button,
            self.upload_button,
            *self.drive.values(),
            self.stop_button,
            self.reset_button,
            self.preview_switch,
        ]

    def editing(self, now: float | None = None) -> float:
        """Seconds until the gait controls have rested `EDITING` s (0: they have)."""
        now = time.monotonic() if now is None else now
        return max(0.0, EDITING - (now - self.last_edit))

    def show(self, gait: Gait) -> None:
        """Show the robot's gait on every control (without sending anything back)."""
        self.gait = gait
        for parameter, slider in self.sliders.items():
            value = parameter.shown(gait)
            if not slider.min <= value <= slider.max:  # beyond the slider: widen it, never clip
                slider.min, slider.max = min(slider.min, value), max(slider.max, value)
            places = parameter.places(value)
            if getattr(slider, "precision", None) != places:
                slider.precision = places
            slider.value = value
        self.stroke_shape.value = gait.stroke.value
        self.step_limit.value = gait.step_limit.value
        if gait.name not in self.preset.options:  # e.g. a gait file's: the robot walks it now
            self.preset.options = [*self.preset.options, gait.name]
        self.preset.value = gait.name
        if self.gait_name.value.strip() in ("", self._shown_name):  # the user typed none
            self.gait_name.value = self._shown_name = gait.name

    def set_gait_names(self, names: dict[str, Any] | None) -> None:
        """The gait dropdown's choices from the robot's `list_gaits` reply: the gaits it can
        walk, presets first (all its gaits where it does not say which), and the robot's own
        gait; the others go to the "not for this robot" note with the robot's reason."""
        if names is None:
            return
        entries = names.get("gaits")
        if entries is None:  # a robot that does not say which gaits it can walk
            entries = [
                {"name": name, "walkable": True}
                for name in (*gait_module.PRESET_NAMES, *names["shipped"], *names["saved"])
            ]
        walkable = [entry["name"] for entry in entries if entry["walkable"]]
        presets = [name for name in gait_module.PRESET_NAMES if name in walkable]
        self.preset.options = list(dict.fromkeys([*presets, *walkable, self.gait.name]))
        if self.gait.name in self.preset.options:
            self.preset.value = self.gait.name
        others = [entry for entry in entries if not entry["walkable"]]
        reasons = "\n".join(
            f"- **{entry['name']}**: {in_page_words(entry.get('why_not') or 'no reason given')}"
            for entry in others
        )
        self.why_not.content = (
            f"<details><summary>not for this robot ({len(others)})</summary>\n\n{reasons}\n\n"
            "</details>"
        )
        self.why_not.visible = bool(others)

    def show_command(self, vx: float, vy: float, wz: float) -> None:
        """Show this walk command on the Drive sliders, sending nothing (a recording's)."""
        with self._driving:
            for axis, value in zip(COMMAND_RANGES, (vx, vy, wz), strict=True):
                self.drive[axis].value = value

    def drive_to(self, vx: float, vy: float, wz: float) -> None:
        """Show this walk command on the Drive sliders and send it."""
        with self._driving:
            for axis, value in zip(COMMAND_RANGES, (vx, vy, wz), strict=True):
                self.drive[axis].value = value
            self._drive(float(vx), float(vy), float(wz))

    # -- the Gait tab ----------------------------------------------------------------------------

    def _build_gait_controls(self, gui: viser.GuiApi, gait_names) -> None:
        self.sliders: dict[Parameter, viser.GuiInputHandle] = {}
        names = [*gait_module.PRESET_NAMES]
        self.preset = gui.add_dropdown(
            "gait",
            options=names,
            initial_value=names[0],
            hint="the gaits this robot can walk: shipped ones and those saved on it",
        )
        # A closed <details>, not a folder: a closed viser folder still shows an empty box.
        self.why_not = gui.add_markdown("", visible=False)
        self.set_gait_names(gait_names)

        @self.preset.on_update
        def _(event) -> None:
            if event.client is not None:
                self.outbox.put(action=("load", self.preset.value))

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
            slider.precision = parameter.places(slider.value)  # viser: the first value's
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

    def _build_files(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Files"):
            self.gait_name = gui.add_text("name", initial_value=self.gait.name)
            self.save_button = save = gui.add_button(
                "Save on the robot", icon=viser.Icon.DEVICE_FLOPPY
            )
            download = gui.add_button("Download gait file", icon=viser.Icon.DOWNLOAD)
            self.upload_button = upload = gui.add_upload_button(
                "Load gait file", icon=viser.Icon.UPLOAD, mime_type=".yaml,.yml"
            )

        @save.on_click
        def _(event) -> None:
            self.outbox.put(action=("save", self.gait_name.value.strip()))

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
            self.outbox.put(action=("file", loaded.model_dump(mode="json")))

    def _choice_callback(self, field: str, dropdown: viser.GuiDropdownHandle):
        def callback(event) -> None:
            if event.client is not None:  # None: set by the studio, to show the robot's value
                self.last_edit = time.monotonic()
                self.outbox.put(gait={field: dropdown.value})

        return callback

    def _slider_callback(self, parameter: Parameter):
        def callback(event) -> None:
            if event.client is None:  # set by the studio itself, to show the robot's value
                return
            self.last_edit = time.monotonic()
            value = self.sliders[parameter].value / parameter.scale
            if parameter.coordinate is None:
                self.outbox.put(gait={parameter.field: value})
                return
            # The other coordinate as the robot has it (a slider may show it clipped).
            foot = list(self.outbox.pending(parameter.field, getattr(self.gait, parameter.field)))
            foot[parameter.coordinate] = value
            self.outbox.put(gait={parameter.field: foot})

        return callback

    # -- the Drive tab ---------------------------------------------------------------------------

    def _build_drive_controls(self, gui: viser.GuiApi) -> None:
        self.drive: dict[str, viser.GuiInputHandle] = {}
        labels = {"vx": "vx forward m/s", "vy": "vy left m/s", "wz": "wz turn left rad/s"}
        for axis, (low, high, step) in COMMAND_RANGES.items():
            slider = gui.add_slider(labels[axis], min=low, max=high, step=step, initial_value=0.0)
            slider.on_update(self._drive_callback)
            self.drive[axis] = slider
        self.stop_button = stop = gui.add_button(
            "Stop walking", icon=viser.Icon.HAND_STOP, color="red", hint="space"
        )
        self.reset_button = reset = gui.add_button(
            "Reset after a fall", icon=viser.Icon.REFRESH, hint="R"
        )
        gui.add_markdown(
            "**Keys**, held: W/S or Shift+↑/↓ forward/back, A/D or Shift+←/→ sideways, Q/E "
            "turn; let go and the robot stops on that axis. Space stops, R resets. The robot "
            "scales a command into its step limits; the Live tab shows what it applied and what "
            "it really walks."
        )
        stop.on_click(lambda _: self.stop())
        reset.on_click(lambda _: self.outbox.put(action=("reset", None)))
        if self.read_only:  # the keys are the replay's (space: play or pause)
            return
        for key, (axis, sign) in KEYS.items():
            name = f"{key[1]}+{key[0]}" if key[1] else key[0]
            held = gui.add_command(
                f"drive: {'+' if sign > 0 else '−'}{axis}",
                hotkey=key[0],
                modifier=key[1],
                description=f"key {name}, held",
            )
            held.on_trigger(lambda _, key=key: self._press(key))
            hotkey, modifier = let_go_hotkey(key)
            let_go = gui.add_command(
                f"drive: let go of {name}",
                hotkey=hotkey,
                modifier=modifier,
                description=f"the page presses it when {name} comes up",
            )
            let_go.on_trigger(lambda _, key=key: self._let_go(key))
        send_let_go_script(gui)
        gui.add_command("drive: stop", hotkey="space").on_trigger(lambda _: self.stop())
        gui.add_command("reset after a fall", hotkey="R").on_trigger(
            lambda _: self.outbox.put(action=("reset", None))
        )

    def _drive_callback(self, event) -> None:
        """A person moved a Drive slider or typed in its box: send the three as they are now
        (the newest values: read under the lock), bringing a typed value beyond a slider's
        range to its end, and saying so."""
        if event.client is None:  # set by the studio itself
            return
        with self._driving:
            values = {axis: float(self.drive[axis].value) for axis in COMMAND_RANGES}
            for axis, value in values.items():
                low, high, _ = COMMAND_RANGES[axis]
                if not low <= value <= high:
                    values[axis] = float(np.clip(value, low, high))
                    self.drive[axis].value = values[axis]
                    self._notify(*_beyond_the_drive_range(axis, value, values[axis]))
            self._drive(*values.values())

    def stop(self) -> None:
        """Stop the robot (space, the Stop walking button): every axis, the keys held too."""
        with self._driving:
            self.held.clear()
            self.drive_to(0.0, 0.0, 0.0)

    def _press(self, key: Key) -> None:
        with self._driving:
            self._drive_axis(*self.held.press(key))

    def _let_go(self, key: Key) -> None:
        with self._driving:
            change = self.held.let_go(key)
            if change is not None:
                self._drive_axis(*change)

    def _drive_axis(self, axis: str, value: float) -> None:
        """Send the command with `axis` at `value` (brought into its slider), the others as
        the sliders have them."""
        with self._driving:
            values = {name: self.drive[name].value for name in COMMAND_RANGES}
            low, high, _ = COMMAND_RANGES[axis]
            values[axis] = float(np.clip(value, low, high))
            self.drive_to(*values.values())

    # -- the View tab ----------------------------------------------------------------------------

    def _build_view_controls(self, gui: viser.GuiApi) -> None:
        scene = self.scene
        follow = gui.add_checkbox("camera follows the body", initial_value=True)
        traces = gui.add_checkbox("paw traces", initial_value=True)
        regions = gui.add_checkbox("step-limit regions", initial_value=True)
        self.preview_switch = preview = gui.add_checkbox(
            "kinematic preview (no physics)",
            initial_value=False,
            hint="show the motion engine's targets on the commanded path, without the simulation",
        )
        light = gui.add_dropdown(
            "light",
            LIGHTS,
            initial_value=scene.lighting.kind,
            hint="plain: no shadows or environment light, for a browser without a GPU (the "
            "page says 'Software WebGL rendering detected'): it then draws about twice as many "
            "frames a second; quadgait studio --light plain starts so. Without a GPU, full "
            "fades the view in over some seconds while its environment light is prepared",
        )

        @follow.on_update
        def _(_) -> None:
            scene.camera.enabled = follow.value

        @traces.on_update
        def _(_) -> None:
            scene.set_traces(traces.value)

        @regions.on_update
        def _(_) -> None:
            scene.regions.visible = regions.value

        @preview.on_update
        def _(_) -> None:
            self._preview(preview.value)

        @light.on_update
        def _(_) -> None:
            scene.lighting.set(light.value)


EDITING = 1.0
"""Seconds the gait controls must rest before the page answers a refused change. Typing 150 at
a person's pace (a key every 0.2 s) sent FH 1 mm, then 1519 mm and 1019 mm: the refusal of the
first digit set the box back to the robot's 119 mm under the typing, and the next digits were
added to that. 1 s is an estimate with room: typing at 40 words a minute is a key about every
0.3 s; a person who pauses longer inside a number gets the answer to what they had typed."""

DRIVE_UNITS = {"vx": "m/s", "vy": "m/s", "wz": "rad/s"}


def _beyond_the_drive_range(axis: str, asked: float, sent: float) -> tuple[str, str, str, float]:
    """The notice for a typed command beyond its Drive slider: title, body, colour, seconds."""
    unit = DRIVE_UNITS[axis]
    low, high, _ = COMMAND_RANGES[axis]
    return (
        f"{axis} {asked:g} {unit} is beyond the Drive range; sent {sent:g} {unit}",
        f"The {axis} slider spans {low:g} to {high:g} {unit}, about what a gait walks: the robot "
        "scales any larger command into its step limits (the status line shows what it "
        "applies).",
        "orange",
        8.0,
    )
