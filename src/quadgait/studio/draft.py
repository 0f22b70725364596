"""How does a motion being designed look before the robot plays it? The draft on the 3D robot.

`DraftView` draws the Motions editor's pose on the studio's 3D robot by kinematics alone (no
physics, nothing sent to the robot): the robot stands level where it was, in the joint sliders'
pose, and a gizmo at each paw moves that paw. A paw dragged is solved for its leg
(`kinematics.solve`, the knee the leg's own); its three angles go to the sliders. A paw the leg
cannot reach, or reaches only past a joint's range, is refused: the page says why and the gizmo
goes back. The draft's trajectory as the robot would play it (`quadgait.motion.plan`: from the
joints now, stretched where a joint would be too fast) can be scrubbed to any time, or played
in real time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence

import numpy as np
import viser

from quadgait import kinematics
from quadgait.motion import Trajectory, paw_in_body_frame, paw_in_leg_frames
from quadgait.robots import Robot

GIZMO_SCALE = 0.06
"""The paw gizmos' size, m: about a paw's travel in a motion, small beside the robot."""


class DraftView:
    """The draft pose on the 3D robot while `on`.

    `draw(torso, joints)` puts the robot's bodies at a pose and returns its paws' world positions
    (4, 3) (the scene's `RobotView.show`); `set_leg(index, angles)` gives a dragged leg's three
    angles (rad) to the sliders; `notify(title, body, colour)` tells the person. `rate`: frames a
    second when a trajectory plays.
    """

    def __init__(
        self,
        scene: viser.SceneApi,
        robot: Robot,
        draw: Callable[[np.ndarray, np.ndarray], np.ndarray],
        set_leg: Callable[[int, np.ndarray], None],
        notify: Callable[..., None],
        rate: float = 30.0,
    ) -> None:
        self.robot, self._draw, self._set_leg, self._notify = robot, draw, set_leg, notify
        self._legs = list(robot.legs.values())
        self._leg_set = kinematics.LegSet.of(self._legs)
        self._rate = rate
        self.on = False
        self.angles = np.zeros(12)
        self.torso = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        self._lock = threading.Lock()
        self._playing: threading.Event | None = None
        self.gizmos = []
        for index, name in enumerate(robot.legs):
            gizmo = scene.add_transform_controls(
                f"/draft/{name}",
                scale=GIZMO_SCALE,
                disable_rotations=True,
                depth_test=False,
                visible=False,
            )
            gizmo.on_update(lambda event, index=index: self._dragged(index, event))
            self.gizmos.append(gizmo)

    # -- on and off ------------------------------------------------------------------------------

    def switch(self, on: bool, angles: Sequence[float], where: Sequence[float] | None) -> None:
        """Show the draft in `angles` (12, rad), standing level at the robot's place `where`
        (its torso pose x y z w x y z, or None: the origin) and facing its way; or stop."""
        self.stop()
        self.on = on
        for gizmo in self.gizmos:
            gizmo.visible = on
        if on:
            self.torso = self._standing(np.asarray(angles, dtype=float), where)
            self.show(angles)

    def _standing(self, angles: np.ndarray, where: Sequence[float] | None) -> np.ndarray:
        """Level, facing the way the robot faces, its lowest paw on the floor."""
        x, y, yaw = 0.0, 0.0, 0.0
        if where is not None:
            w, qx, qy, qz = where[3:7]
            x, y = where[0], where[1]
            yaw = float(np.arctan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)))
        lowest = float(paw_in_body_frame(self.robot, angles)[:, 2].min())
        height = self.robot.paw_radius - lowest
        return np.array([x, y, height, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])

    # -- drawing ---------------------------------------------------------------------------------

    def show(self, angles: Sequence[float]) -> None:
        """Draw the draft robot in these joint angles (12, rad), its gizmos at its paws."""
        if not self.on:
            return
        with self._lock:
            self.angles = np.array(angles, dtype=float).reshape(12)
            paws = self._draw(self.torso, self.angles)
            for gizmo, paw in zip(self.gizmos, paws, strict=True):
                gizmo.position = paw

    def scrub(self, trajectory: Trajectory, at: float) -> None:
        """Draw the trajectory's pose at `at` s (held at its ends)."""
        self.stop()
        self.show(trajectory.at(at))

    def play(
        self,
        trajectory: Trajectory,
        then: Callable[[], None] | None = None,
        at: Callable[[float], None] | None = None,
    ) -> None:
        """Play the trajectory on the draft robot in real time from its start, calling `at`
        with the time of each pose drawn, then `then`."""
        self.stop()
        playing = self._playing = threading.Event()

        def run() -> None:
            start = time.monotonic()
            while not playing.is_set() and self.on:
                now = min(time.monotonic() - start, trajectory.duration)
                self.show(trajectory.at(now))
                if at is not None:
                    at(now)
                if now >= trajectory.duration:
                    break
                playing.wait(1.0 / self._rate)
            ended = not playing.is_set()
            if self._playing is playing:
                self._playing = None
            if then is not None and ended:
                then()

        threading.Thread(target=run, name="studio-draft", daemon=True).start()

    @property
    def playing(self) -> bool:
        return self._playing is not None

    def stop(self) -> None:
        """Stop a trajectory playing (it stays at the pose it reached)."""
        if self._playing is not None:
            self._playing.set()
            self._playing = None

    # -- a paw dragged ---------------------------------------------------------------------------

    def move_paw(self, index: int, world: Sequence[float], quiet: bool = False) -> bool:
        """Leg `index`'s paw to this world position (m): its leg solved, its three angles to the
        sliders and drawn. False if out of reach or past a joint's range: then, unless `quiet`
        (a drag still under way), said, and the gizmo back on the paw."""
        leg = self._legs[index]
        body = self._in_body(np.asarray(world, dtype=float))
        paws = paw_in_body_frame(self.robot, self.angles)
        paws[index] = body
        solved, reachable = kinematics.solve(self._leg_set, paw_in_leg_frames(self.robot, paws))
        inside = kinematics.within_limits(self._leg_set, solved)
        if not (reachable[index] and inside[index]):
            if quiet:
                return False
            point = ", ".join(f"{value * 1000:.0f}" for value in body)
            if not reachable[index]:
                reason = "is out of the leg's reach"
            else:
                joint = int(np.argmax((solved[index] < leg.lower) | (solved[index] > leg.upper)))
                spec = leg.joints[joint]
                reason = (
                    f"needs {spec.name} at {np.degrees(solved[index, joint]):.0f}°, outside its "
                    f"range {np.degrees(spec.lower):.0f}° to {np.degrees(spec.upper):.0f}°"
                )
            self._notify(
                f"The {leg.name} paw cannot go there",
                f"({point}) mm in the body frame {reason}.",
                "orange",
            )
            self.show(self.angles)  # the gizmo back on the paw
            return False
        angles = self.angles.copy()
        angles[3 * index : 3 * index + 3] = solved[index]
        self._set_leg(index, solved[index])
        self.show(angles)
        return True

    def _dragged(self, index: int, event) -> None:
        # While the gizmo moves, the leg follows where it can; where the drag ends is judged.
        if self.on and event.phase in ("update", "end"):
            self.move_paw(index, event.target.position, quiet=event.phase == "update")

    def _in_body(self, world: np.ndarray) -> np.ndarray:
        """A world point in the draft robot's body frame (level, turned by its yaw)."""
        w, z = self.torso[3], self.torso[6]
        yaw = 2 * np.arctan2(z, w)
        offset = world - self.torso[:3]
        cos, sin = np.cos(yaw), np.sin(yaw)
        return np.array([cos * offset[0] + sin * offset[1], -sin * offset[0] + cos * offset[1],
                         offset[2]])  # fmt: skip
