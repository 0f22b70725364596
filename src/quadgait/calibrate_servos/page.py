"""`quadgait calibrate-servos --page`: the servo calibration guide in the browser.

The page shows the robot in its reference pose in 3D (the same model and view as the studio's:
`quadgait.studio.scene.RobotView`), lifted as the real one should be, with a marker on the
joint being calibrated; beside it, what that joint should look like and which way a positive
turn moves its paw (`quadgait.hardware.servo_guide.expectation`), nudge buttons, the test move
and its answer, next/back, Save and Cancel: the studio's Servos tab's controls
(`quadgait.studio.servo_calibration`), driving the `Guide` here. Closing the page leaves the
robot holding its pose; Stop (or Ctrl-C) lies it down and makes the servos limp.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import viser

from quadgait import gait as gait_module
from quadgait import motion, stopping
from quadgait.hardware.servo_guide import Guide
from quadgait.studio.scene import Floor, RobotView
from quadgait.studio.servo_calibration import LIFT, MARKER, CalibrationControls


class GuidePage:
    """One guide on one viser page (any number of browsers may watch it)."""

    def __init__(self, guide: Guide, host: str = "127.0.0.1", port: int = 8090):
        self.guide = guide
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.url = f"http://{host}:{self.server.get_port()}"
        self.finished = threading.Event()
        robot = guide.robot
        self.standing = motion.standing_pose(robot, gait_module.resolve(robot.default_gait, robot))
        self.server.gui.configure_theme(control_width="large", dark_mode=False)
        self.view = RobotView(self.server, robot)
        Floor(self.server)
        size = float(robot.body.size[0])  # the body's length sets the view's scale
        self.marker = self.server.scene.add_icosphere(
            "/joint", radius=0.07 * size, color=MARKER, position=(0.0, 0.0, 0.0)
        )
        self._size = size
        gui = self.server.gui
        self.title = gui.add_markdown(f"## Servo calibration: {robot.title}")
        self.controls = CalibrationControls(
            gui, self._act, on_report=self._draw, intro=None, startable=False
        )
        self.stop = gui.add_button("Stop: lie down, limp", color="red")
        self.stop.on_click(lambda _: self.finished.set())

    def start(self) -> None:
        self.controls.status.content = "moving to the reference pose…"
        self.guide.start()
        self.controls.status.content = ""
        self.controls.show(self.guide.report())

    def _act(self, action: str, **fields: Any) -> dict[str, Any]:
        return self.guide.act(action, self.standing, **fields)

    def _draw(self, report: dict[str, Any]) -> None:
        """The reference pose, lifted, with the marker on the joint being calibrated, and the
        camera on it."""
        pose = np.asarray(report["reference"], dtype=float)
        torso = self.view.resting_torso(pose, lift=LIFT)
        self.view.show(torso, pose)
        anchor = self.view.anchor(torso, pose, report["joint"])
        self.marker.position = tuple(anchor)
        # Seen from in front and to the leg's side, a little above: the leg and its joint
        # in view, the body behind them.
        side = 1.0 if anchor[1] >= 0 else -1.0
        camera = self.server.initial_camera
        camera.position = anchor + self._size * np.array([2.2, 1.6 * side, 0.8])
        camera.look_at = anchor
        for client in self.server.get_clients().values():
            client.camera.position = camera.position
            client.camera.look_at = anchor

    def close(self) -> None:
        self.server.stop()
        self.guide.close()


def serve_page(guide: Guide, host: str, port: int) -> int:
    """Run the page until Stop or Ctrl-C; then the robot lies down and goes limp."""
    page = GuidePage(guide, host, port)
    print(f"servo calibration: open {page.url}", flush=True)
    try:
        page.start()
        while not page.finished.wait(0.2):
            if stopping.requested():
                break
    finally:
        page.close()
    return 0 if guide.saved is not None else stopping.STOPPED
