"""What would the motion engine alone do? The studio's kinematic preview, in real time.

While it is on, `KinematicPreview` runs `quadgait.preview.KinematicWalk` (the engine and dead
reckoning, no physics) on its own thread, one engine frame per frame period (8 ms), with the
studio's walk command and the robot's gait, and shows its pose at the telemetry rate.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from quadgait.gait import Gait
from quadgait.preview import KinematicWalk
from quadgait.robots import Robot


class KinematicPreview:
    """The preview of `robot`: `switch` it on or off; `show(torso, joints)` draws each pose.

    `command()` gives the walk command to preview (m/s, m/s, rad/s); `rate` is the drawing rate, Hz.
    """

    def __init__(
        self,
        robot: Robot,
        command: Callable[[], tuple[float, float, float]],
        show: Callable[[np.ndarray, np.ndarray], None],
        rate: float,
    ) -> None:
        self.robot, self._command, self._show, self._rate = robot, command, show, rate
        self.walk: KinematicWalk | None = None
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="studio-preview", daemon=True)
        self._thread.start()

    @property
    def on(self) -> bool:
        return self.walk is not None

    def switch(self, on: bool, gait: Gait) -> None:
        """Start the preview afresh (at the origin) with `gait`, or stop it."""
        with self._lock:
            self.walk = KinematicWalk(self.robot, gait) if on else None

    def set_gait(self, gait: Gait) -> None:
        """The robot's new gait, applied as the robot's engine applies it."""
        with self._lock:
            if self.walk is not None:
                self.walk.engine.set_gait(gait)

    def close(self) -> None:
        self._closing.set()
        self._thread.join(timeout=3.0)

    def _loop(self) -> None:
        drawn = deadline = 0.0
        while not self._closing.is_set():
            with self._lock:
                walk = self.walk
                if walk is not None:
                    walk.step(self._command())
                    pose = walk.pose()
                    frame = walk.engine.frame
            if walk is None:
                self._closing.wait(0.1)
                deadline = 0.0
                continue
            now = time.monotonic()
            if now - drawn >= 1.0 / self._rate:
                drawn = now
                self._show(*pose)
            deadline = max(deadline + frame, now)  # no catching up after a stall
            pause = deadline - time.monotonic()
            if pause > 0:
                time.sleep(pause)
