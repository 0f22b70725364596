"""How does a person calibrate a real robot's servos from a page? `CalibrationControls`.

The controls of the servo calibration guide (`quadgait.hardware.servo_guide.Guide`): what the
joint being calibrated should look like and which way a positive turn moves its paw, nudge
buttons, the offset slider, the test move and its answer, next and previous joint, Save and
stand, Cancel. They drive a guide through `act(action, **fields)`, which returns the guide's
report (`Guide.report`: plain JSON) or raises `ValueError` with what cannot be done; they show
that report, and hand it to `on_report` for the 3D view.

Two pages use them: the studio's Servos tab, where `act` is the robot's `calibrate_servos`
request (the robot runs the guide), and `quadgait calibrate-servos --page`, where `act` is the
guide itself. Every button waits while the servos move; a press during a move is dropped.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from quadgait.link.client import RobotClient, RobotError
from quadgait.studio.scene import RobotView

NUDGES = (0.2, 1.0, 5.0)
"""Degrees the nudge buttons move a joint: small, normal, large."""
SLIDER = 20.0
"""° either way the offset slider reaches (as far as the guide lets a joint's offset go,
`quadgait.hardware.servo_guide.LIMIT`)."""
INTRO = (
    "Calibrate this robot's twelve servos, joint by joint. **Lift the robot so its paws hang "
    "free** first: the legs move to the reference pose, and the robot does not walk until you "
    "Save or Cancel."
)
LIFT = 0.05
"""m a robot being calibrated is drawn above the floor (it hangs lifted; a real robot does
not measure its torso's pose)."""
MARKER = (230, 160, 0)
"""The colour of the marker on the joint being calibrated."""
NO_SERVOS = (
    "**Servo calibration is for a real robot**, and this one's servos are simulated (or "
    "recorded): there is nothing to calibrate. To calibrate a Stanford Pupper or a robot on "
    "Dynamixel servos, start it and open the studio on it:\n\n"
    "`quadgait robot --robot pupper --backend pupper --servos my-servos.yaml`  \n"
    "`quadgait studio --robot 127.0.0.1:7710`\n\n"
    "docs/hardware.md walks through it."
)

Act = Callable[..., dict[str, Any]]


def _ignore(_: dict[str, Any]) -> None:
    pass


class CalibrationControls:
    """The guide's controls in `gui`'s current container (this module's docstring).

    `intro`: what to say above them (None: nothing); `startable`: whether they offer Start
    (the studio's tab) or the guide starts by itself (the calibration page)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        act: Act,
        on_report: Callable[[dict[str, Any]], None] = _ignore,
        intro: str | None = INTRO,
        startable: bool = True,
    ) -> None:
        self._act_on_guide, self._on_report = act, on_report
        self._lock = threading.Lock()
        self.report: dict[str, Any] | None = None
        if intro is not None:
            gui.add_markdown(intro)
        self.start = gui.add_button(
            "Start calibration",
            color="orange",
            hint="the legs move to the reference pose: lift the robot first",
            visible=startable,
        )
        self.where = gui.add_markdown("")
        self.turn = gui.add_markdown("")
        self.nudges = gui.add_button_group(
            "Nudge (°)", [f"{-n:+g}" for n in reversed(NUDGES)] + [f"{n:+g}" for n in NUDGES]
        )
        self.offset = gui.add_slider(
            "Offset (°)",
            min=-SLIDER,
            max=SLIDER,
            step=0.1,
            initial_value=0.0,
            hint="this joint's nudges in all: drag, or type, until the leg matches",
        )
        self.test = gui.add_button("Test move", hint="turn the joint a little positive and back")
        self.answer = gui.add_button_group("The test move went", ["as said", "the other way"])
        self.next = gui.add_button("Next joint", hint="this joint matches: go on")
        self.back = gui.add_button("Previous joint")
        self.save = gui.add_button(
            "Save and stand", color="green", hint="write the calibration, stand, compare paws"
        )
        self.cancel = gui.add_button(
            "Cancel calibration",
            hint="put the servos' calibration back as it was, and stand",
        )
        self.status = gui.add_markdown("")
        self._guiding = (
            self.where,
            self.turn,
            self.nudges,
            self.offset,
            self.test,
            self.answer,
            self.next,
            self.back,
            self.save,
            self.cancel,
        )
        self._startable = startable
        self._show_started(False)
        self.start.on_click(lambda _: self._act("start", said="at the reference pose"))
        self.nudges.on_click(lambda event: self._nudge(float(event.target.value)))
        self.offset.on_update(self._slid)
        self.test.on_click(lambda _: self._act("test", said="tested: which way did it turn?"))
        self.answer.on_click(
            lambda event: self._act("confirm", as_expected=event.target.value == "as said")
        )
        self.next.on_click(lambda _: self._act("next"))
        self.back.on_click(lambda _: self._act("back"))
        self.save.on_click(lambda _: self._act("save"))
        self.cancel.on_click(
            lambda _: self._act("cancel", said="calibration given up: the servos are as before")
        )

    # -- what the buttons do -----------------------------------------------------------------

    def _act(self, action: str, said: str = "", **fields: Any) -> None:
        if not self._lock.acquire(blocking=False):
            return  # the servos are still moving for the last press
        buttons = (self.start, self.test, self.next, self.back, self.save, self.cancel)
        try:
            for button in buttons:  # (viser's button groups cannot be disabled)
                button.disabled = True
            before = self.report
            report = self._act_on_guide(action, **fields)
            self.status.content = said or self._said(action, before, report, fields)
            self.show(report)
        except ValueError as error:
            self.status.content = f"⚠️ {error}"
        finally:
            for button in buttons:
                button.disabled = False
            self._lock.release()

    def _nudge(self, degrees: float) -> None:
        self._act("nudge", degrees=degrees)

    def _slid(self, event: viser.GuiEvent) -> None:
        """The slider says how far this joint is nudged in all (moved by a person: a value
        the page sets itself comes with no client)."""
        report = self.report
        if event.client is None or report is None or not report["started"]:
            return
        if abs(float(self.offset.value) - report["nudged"]) >= 0.05:
            self._act("offset", degrees=float(self.offset.value))

    @staticmethod
    def _said(action: str, before: dict | None, report: dict, fields: dict) -> str:
        joint = report["joint"]
        if action in ("nudge", "offset"):
            moved = report["nudged"] - (before["nudged"] if before else 0.0)
            return f"{joint} moved {moved:+.4g}° ({report['nudged']:+.1f}° in all)"
        if action == "confirm":
            return (
                "direction confirmed"
                if fields.get("as_expected", True)
                else "direction reversed (the leg holds where it was): test it again"
            )
        if action == "next":
            return "all twelve done: Save and stand" if report["finished"] else "next joint"
        if action == "save":
            return f"saved `{report['saved']}`. {report['check']}"
        return ""

    # -- what the page shows -------------------------------------------------------------------

    def show(self, report: dict[str, Any]) -> None:
        """Show where the guide is (its `report`)."""
        self.report = report
        started = bool(report["started"])
        self._show_started(started)
        if started and not report["finished"]:
            self.where.content = (
                f"**Joint {report['index'] + 1} of 12** ({report['done']} done). Make it look "
                f"like this:\n\n{report['where']}."
            )
            self.turn.content = f"Then test its direction: {report['turn']}."
        elif started:
            self.where.content = (
                "**All twelve joints done.** Save to write the file and stand the robot."
            )
            self.turn.content = ""
        nudged = round(float(report["nudged"]), 1)
        if abs(nudged) <= SLIDER and abs(self.offset.value - nudged) > 0.05:
            self.offset.value = nudged  # (no client: `_slid` leaves it)
        self._on_report(report)

    def _show_started(self, started: bool) -> None:
        self.start.visible = self._startable and not started
        for control in self._guiding:
            control.visible = started


class ServosTab:
    """The studio's Servos tab: the calibration of a real robot's servos, each step the
    robot's `calibrate_servos` (docs/protocol.md), with a marker on the joint in the 3D view.
    A robot without servos to calibrate (simulated, or a recording) gets a note saying how to
    calibrate a real one."""

    def __init__(
        self,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        view: RobotView,
        client: Callable[[], RobotClient | None],
        available: bool,
        on_change: Callable[[], None] = lambda: None,
    ) -> None:
        self.view, self._client, self._on_change = view, client, on_change
        self.controls: CalibrationControls | None = None
        if not available:
            gui.add_markdown(NO_SERVOS)
            return
        size = float(view.robot.body.size[0])
        self.marker = scene.add_icosphere(
            "/calibration/joint", radius=0.07 * size, color=MARKER, visible=False
        )
        # The joint's name beside it, drawn over everything (a hip's axis is inside the body).
        self.label = scene.add_label(
            "/calibration/name", "", visible=False, depth_test=False, anchor="bottom-left"
        )
        self.controls = CalibrationControls(gui, self._act, on_report=self._mark)
        with contextlib.suppress(ValueError):  # a calibration under way (a studio restarted)
            self.controls.show(self._act("status"))

    def _act(self, action: str, **fields: Any) -> dict[str, Any]:
        client = self._client()
        if client is None:
            raise ValueError("not connected to the robot")
        try:
            result = client.calibrate_servos(action, **fields)
        except RobotError as error:
            raise ValueError(error.message) from None
        except (ConnectionError, TimeoutError, OSError) as error:
            raise ValueError(f"the robot did not answer: {error}") from None
        self._on_change()
        return result["calibration"]

    def _mark(self, report: dict[str, Any]) -> None:
        """The marker on the joint being calibrated, where the robot holds the reference pose."""
        shown = bool(report["started"]) and not report["finished"]
        if shown:
            pose = np.asarray(report["reference"], dtype=float)
            torso = self.view.resting_torso(pose, lift=LIFT)
            anchor = tuple(self.view.anchor(torso, pose, report["joint"]))
            self.marker.position = self.label.position = anchor
            self.label.text = f"◀ {report['joint']}"
        self.marker.visible = self.label.visible = shown
