"""What does the robot look like right now? Its bodies in the studio's 3D view (paper Fig. 5).

The view is built from the same MuJoCo model the simulation runs (`quadgait.sim.model`), so
what you see is the simulated body: a pose (torso x y z, quaternion w x y z, and the twelve
joint angles, from telemetry or the kinematic preview) goes through MuJoCo's forward kinematics
and places one scene frame per body. Around it: a floor grid that stays under the robot, each
paw's recent trace, each leg's step-limit region on the floor under it (Fig. 7), a camera
that follows the body, and a note on each new page until its 3D view has drawn the robot.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque

import mujoco
import numpy as np
import trimesh
import viser

from quadgait.posture import yaw_roll_pitch
from quadgait.robots import LEG_NAMES, Robot
from quadgait.sim.model import compile_model

TORSO_COLOUR = (200, 70, 0)
"""The torso's colour in the view (a test finds the robot on the page by it)."""
LIMB_COLOUR = (70, 70, 80)
PAW_COLOUR = (30, 30, 30)
LEG_COLOURS = {
    "fl": (31, 119, 180),
    "fr": (214, 39, 40),
    "rl": (44, 160, 44),
    "rr": (148, 103, 189),
}
SEEN = 1e-4
"""m: the least move of a paw or of the body that a redraw of their paths would show (a
standing simulated robot's paws tremble by micrometres); smaller, nothing is sent, so that a
page draws its 3D view only when something in it moved."""
TRACE_SECONDS = 3.0


def _within_seen(points: np.ndarray, drawn: np.ndarray) -> bool:
    """Whether `points` lie within `SEEN` of `drawn` (the same shape), each coordinate."""
    return bool(np.allclose(points, drawn, rtol=0.0, atol=SEEN))


class RobotView:
    """The robot's bodies as scene nodes, moved to each pose `show` is given."""

    def __init__(self, server: viser.ViserServer, robot: Robot, root: str = "/robot") -> None:
        self.server = server
        self.robot = robot
        self.model = compile_model(robot)
        self.data = mujoco.MjData(self.model)
        self._reckoning = mujoco.MjData(self.model)  # for `paws`, on another thread than `show`
        self._anchoring = mujoco.MjData(self.model)  # for `anchor`, on yet another
        self._anchor_lock = threading.Lock()
        self._paws = [self.model.site(f"{name}_paw").id for name in LEG_NAMES]
        self._frames: list[tuple[int, viser.FrameHandle]] = []
        scene = server.scene
        torso = self.model.body("torso").id
        for body in range(1, self.model.nbody):
            geoms = [g for g in range(self.model.ngeom) if self.model.geom_bodyid[g] == body]
            geoms = [g for g in geoms if self.model.geom_rgba[g, 3] > 0]
            if not geoms:
                continue
            name = f"{root}/{self.model.body(body).name}"
            frame = scene.add_frame(name, show_axes=False)
            self._frames.append((body, frame))
            for geom in geoms:
                colour = TORSO_COLOUR if body == torso else LIMB_COLOUR
                _add_geom(scene, f"{name}/g{geom}", self.model, geom, colour)

    def show(self, torso: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """Put the bodies at this pose; returns the paws' world positions (4, 3)."""
        data = self.data
        data.qpos[:7] = torso
        data.qpos[7:] = joints
        mujoco.mj_kinematics(self.model, data)
        with self.server.atomic():
            for body, frame in self._frames:
                frame.position = data.xpos[body]
                frame.wxyz = data.xquat[body]
        return data.site_xpos[self._paws].copy()

    def paws(self, torso: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """The paws' world positions (4, 3) at this pose, drawing nothing (a replay's traces)."""
        data = self._reckoning
        data.qpos[:7] = torso
        data.qpos[7:] = joints
        mujoco.mj_kinematics(self.model, data)
        return data.site_xpos[self._paws].copy()

    def anchor(self, torso: np.ndarray, joints: np.ndarray, joint: str) -> np.ndarray:
        """Where joint `joint` (its name) is in the world (3,) at this pose, drawing nothing."""
        with self._anchor_lock:
            data = self._anchoring
            data.qpos[:7] = torso
            data.qpos[7:] = joints
            mujoco.mj_kinematics(self.model, data)
            return np.asarray(data.xanchor[self.model.joint(joint).id], dtype=float).copy()

    def resting_torso(
        self, joints: np.ndarray, odometry: np.ndarray | None = None, lift: float = 0.0
    ) -> np.ndarray:
        """A torso pose (7,) for a body that does not measure its own (a real robot): level,
        where its `odometry` (x, y, yaw) says, at the height at which its lowest paw touches
        the floor, or `lift` m above it (a robot lifted for its servos' calibration)."""
        x, y, yaw = (0.0, 0.0, 0.0) if odometry is None else (float(v) for v in odometry[:3])
        torso = np.array([0.0, 0.0, 0.0, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        lowest = self.paws(torso, joints)[:, 2].min()
        torso[:3] = x, y, lift - lowest + self.robot.paw_radius
        return torso


class PawTraces:
    """Each paw's path over the last few seconds, drawn on the floor and in the air."""

    def __init__(self, server: viser.ViserServer, rate: float, root: str = "/traces") -> None:
        self.points: deque[np.ndarray] = deque(maxlen=max(2, round(TRACE_SECONDS * rate)))
        # Both ends of a segment in its leg's colour: (4, 2, 3), one segment per leg.
        self._colours = np.repeat(
            np.array([LEG_COLOURS[name] for name in LEG_NAMES], dtype=np.uint8)[:, None], 2, axis=1
        )
        self._drawn: np.ndarray | None = None  # the path last sent (n, 4, 3)
        self._lines = server.scene.add_line_segments(
            root,
            points=self._empty(),
            colors=self._colours,
            thickness=2.0,
            thickness_units="screen",
        )

    @staticmethod
    def _empty() -> np.ndarray:
        return np.zeros((4, 2, 3), np.float32)

    def add(self, paws: np.ndarray) -> None:
        self.points.append(np.asarray(paws, dtype=np.float32))

    def draw(self) -> None:
        if len(self.points) < 2:
            return
        path = np.stack(self.points)  # (n, 4, 3)
        drawn = self._drawn
        if drawn is not None and drawn.shape == path.shape and _within_seen(path, drawn):
            return  # a robot standing still: the page has it (and draws nothing anew)
        self._drawn = path
        segments = np.stack((path[:-1], path[1:]), axis=2)  # (n-1, 4, 2, 3)
        segments = segments.transpose(1, 0, 2, 3).reshape(-1, 2, 3)
        self._lines.points = segments
        self._lines.colors = np.repeat(self._colours, len(path) - 1, axis=0)

    def clear(self) -> None:
        self.points.clear()
        self._drawn = None
        self._lines.points = self._empty()
        self._lines.colors = self._colours


class OdometryPaths:
    """Where the body went (its torso, measured) and where the robot's odometry says it went
    (dead reckoning of the applied command through the gait's calibration), side by side on the
    floor: both in the frame the robot started in, which is the simulated world's.

    Each path is drawn in pieces of `PIECE` points: a redraw sends only the newest piece, and a
    full piece stays drawn as it is (a path minutes long is never sent again as a whole).
    """

    BODY_COLOUR = (40, 40, 40)
    ODOMETRY_COLOUR = (230, 120, 0)
    POINTS = 3000
    """The most points kept of each path (about 4 minutes at the studio's telemetry rate)."""
    PIECE = 300
    """Points in one piece of a drawn path (10 s at the studio's telemetry rate)."""

    def __init__(self, server: viser.ViserServer, root: str = "/paths") -> None:
        self._scene, self._root = server.scene, root
        self._colours = {"body": self.BODY_COLOUR, "odometry": self.ODOMETRY_COLOUR}
        self.body: deque[np.ndarray] = deque(maxlen=self.POINTS)
        self.odometry: deque[np.ndarray] = deque(maxlen=self.POINTS)
        # The piece being drawn (its first point is the last of the piece before), and the
        # finished pieces' line sets, oldest first.
        self._recent: dict[str, list[np.ndarray]] = {name: [] for name in self._colours}
        self._finished: dict[str, deque] = {name: deque() for name in self._colours}
        self._pieces = dict.fromkeys(self._colours, 0)  # pieces made of each path
        self._lines = {name: self._new_piece(name) for name in self._colours}
        self._changed = dict.fromkeys(self._colours, False)  # a point added since drawn

    def _new_piece(self, name: str):
        self._pieces[name] += 1
        return self._scene.add_line_segments(
            f"{self._root}/{name}-{self._pieces[name]}",
            points=np.zeros((1, 2, 3), np.float32),
            colors=np.array(self._colours[name], np.uint8),
            thickness=3.0,
            thickness_units="screen",
        )

    def add(self, torso: np.ndarray, odometry: np.ndarray) -> None:
        """One telemetry message's torso pose and odometry pose (x, y, yaw)."""
        lift = 0.002  # a little above the floor, so the lines are not hidden in it
        for name, pose in (("body", torso), ("odometry", odometry)):
            point = np.array([pose[0], pose[1], lift], np.float32)
            getattr(self, name).append(point)
            recent = self._recent[name]
            if not recent or not _within_seen(point, recent[-1]):
                recent.append(point)
                self._changed[name] = True

    def error(self) -> float | None:
        """How far the odometry is from the body now, m."""
        if not self.body:
            return None
        return float(np.hypot(*(self.odometry[-1][:2] - self.body[-1][:2])))

    def draw(self) -> None:
        """Send the newest piece of each path (and start a new piece where it is full)."""
        for name, recent in self._recent.items():
            if len(recent) < 2 or not self._changed[name]:
                continue
            self._changed[name] = False
            points = np.stack(recent)
            self._lines[name].points = np.stack((points[:-1], points[1:]), axis=1)
            if len(recent) > self.PIECE:
                finished = self._finished[name]
                finished.append(self._lines[name])
                self._lines[name] = self._new_piece(name)
                self._recent[name] = [recent[-1]]
                while len(finished) * self.PIECE > self.POINTS:  # as long as the path kept
                    finished.popleft().remove()

    def clear(self) -> None:
        self.body.clear()
        self.odometry.clear()
        for name in self._colours:
            while self._finished[name]:
                self._finished[name].popleft().remove()
            self._recent[name] = []
            self._lines[name].points = np.zeros((1, 2, 3), np.float32)


class StepRegions:
    """Each leg's step-limit region (where its landing point may go) on the floor under it."""

    def __init__(self, server: viser.ViserServer, root: str = "/steps") -> None:
        self._frame = server.scene.add_frame(root, show_axes=False)
        self._lines: viser.LineSegmentsHandle | None = None
        self._server, self._root = server, root

    def set_outlines(self, outlines: np.ndarray) -> None:
        """Outlines (4, n, 2) in the body frame, m (x forward, y left), closed."""
        segments = []
        colours = []
        for index, name in enumerate(LEG_NAMES):
            ring = np.column_stack((outlines[index], np.full(len(outlines[index]), 0.002)))
            segments.append(np.stack((ring[:-1], ring[1:]), axis=1))
            colours.append(np.tile(LEG_COLOURS[name], (len(ring) - 1, 2, 1)))
        points = np.concatenate(segments).astype(np.float32)
        colour_array = np.concatenate(colours).astype(np.uint8)
        if self._lines is None:
            self._lines = self._server.scene.add_line_segments(
                f"{self._root}/outlines",
                points=points,
                colors=colour_array,
                thickness=2.5,
                thickness_units="screen",
            )
        else:
            self._lines.points = points
            self._lines.colors = colour_array

    @property
    def visible(self) -> bool:
        return self._frame.visible

    @visible.setter
    def visible(self, on: bool) -> None:
        self._frame.visible = on

    def follow(self, torso: np.ndarray) -> None:
        """Carry the regions with the body: its x, y and heading, on the floor."""
        yaw = float(yaw_roll_pitch(np.asarray(torso[3:7]))[0])
        self._frame.position = (float(torso[0]), float(torso[1]), 0.0)
        self._frame.wxyz = (float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2)))


class FollowCamera:
    """Keeps every page's camera on the body; each page orbits and zooms as it likes.

    A new page is placed behind the robot's left once its browser has reported a camera (until
    then viser has none to move). A slow page may apply its own far start-up view after that,
    so for a while a page seen from far away is placed again. While following, a page's camera
    is moved with the body so that it keeps looking at it, from the angle and distance chosen.
    """

    OFFSET = np.array([-0.45, -0.55, 0.25])
    """Where a new page's camera starts, from the body centre, m."""
    CHECK = 30.0
    """Seconds after placing a page during which a far view (a start-up view) is replaced."""
    FAR = 2.0
    """A camera this far from what it looks at, m, has not been placed by the studio."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self.enabled = True
        self._placed: dict[int, float] = {}  # client -> when the studio placed its camera
        server.on_client_disconnect(lambda client: self._placed.pop(client.client_id, None))

    def follow(self, position: np.ndarray) -> None:
        target = np.asarray(position, dtype=float)
        now = time.monotonic()
        for client_id, client in self.server.get_clients().items():
            camera = client.camera
            try:
                aim, eye = np.asarray(camera.look_at), np.asarray(camera.position)
            except AssertionError:  # the browser has not reported a camera yet
                continue
            placed = self._placed.get(client_id)
            far = np.linalg.norm(eye - aim) > self.FAR
            if placed is None or (far and now - placed < self.CHECK):
                camera.position = target + self.OFFSET
                camera.look_at = target  # after position: it aims the camera
                self._placed.setdefault(client_id, now)
            elif self.enabled:
                shift = target - aim
                shift[2] = 0.0  # the body's bobbing would shake the view
                if np.hypot(shift[0], shift[1]) > 1e-3:
                    # Moving a viser camera moves its look-at point with it: same angle.
                    camera.position = eye + shift


LIGHTS = ("full", "plain")
"""How the 3D view is lit. `full`: viser's lights, their shadows and its environment map (image
based light), as a browser with a GPU draws them at no cost. `plain`: one sky light and viser's
lights without shadows or environment map, for a browser that draws WebGL in software (viser
then notes "Software WebGL rendering detected"): there it draws about twice as many frames a
second at the same CPU (bench/bench_page.py --light), and what waits on its frames (a click,
a key) is answered sooner."""


def check_light(kind: str) -> str:
    """`kind` if it is one of `LIGHTS`, else a ValueError naming them."""
    if kind not in LIGHTS:
        raise ValueError(f"light: one of {', '.join(LIGHTS)}; got {kind!r}")
    return kind


class Lighting:
    """The 3D view's light, one of `LIGHTS`, changed at any time (the View tab's "light")."""

    def __init__(self, server: viser.ViserServer, kind: str = "full") -> None:
        self.server, self.kind = server, "full"  # a page's own light until told otherwise
        self._sky: viser.HemisphereLightHandle | None = None
        self.set(kind)

    def set(self, kind: str) -> None:
        """Light the view as `kind` says, on every page open now or later."""
        if check_light(kind) == self.kind:
            return
        scene = self.server.scene
        plain = kind == "plain"
        scene.configure_default_lights(enabled=True, cast_shadow=not plain)
        scene.configure_environment_map(None if plain else "city")  # city: viser's default
        if plain:
            self._sky = scene.add_light_hemisphere("/sky", intensity=2.0)
        elif self._sky is not None:
            self._sky.remove()
            self._sky = None
        self.kind = kind


class Floor:
    """A floor grid that stays under the robot however far it walks.

    The grid is `SIZE` m square; when the body leaves its centre it moves under the body again,
    in whole sections: every line then lands where a line was, so the floor does not slide
    under the robot, only its far edges move.
    """

    SIZE = 4.0
    CELL = 0.05
    SECTION = 0.25
    """m: the grid's fine and bold lines."""

    def __init__(self, server: viser.ViserServer, root: str = "/floor") -> None:
        self.centre = (0.0, 0.0)
        self._grid = server.scene.add_grid(
            root,
            width=self.SIZE,
            height=self.SIZE,
            cell_size=self.CELL,
            section_size=self.SECTION,
            plane="xy",
            position=(0.0, 0.0, 0.0),
        )

    def follow(self, position) -> None:
        """Keep the grid under `position` (x, y, ... m): re-centred on the nearest section."""
        centre = tuple(float(round(value / self.SECTION) * self.SECTION) for value in position[:2])
        if centre != self.centre:
            self.centre = centre
            self._grid.position = (*centre, 0.0)


class LoadingNote:
    """Tells each new page that its 3D robot is on its way, until its 3D view has drawn it.

    A page shows its controls in a second or two, but its first 3D frame can take many more
    (software WebGL compiles every shader first: 5 to 23 s seen). The note goes once a pose has
    been sent and the page has then rendered a frame for the studio (a tiny `get_render`): the
    robot is drawn there by then.
    """

    TITLE = "Loading the 3D robot…"
    WAIT = 300.0
    """s: how long a page may take to draw its first frame before the note is dropped anyway."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.posed = threading.Event()
        self.notes: dict[int, viser.NotificationHandle] = {}  # client id -> its note
        server.on_client_connect(self._greet)

    def _greet(self, client: viser.ClientHandle) -> None:
        self.notes[client.client_id] = client.add_notification(
            self.TITLE,
            "The robot appears here once this page has drawn its first 3D frame.",
            loading=True,
            with_close_button=False,
        )
        threading.Thread(
            target=self._remove_once_drawn, args=(client,), name="studio-loading", daemon=True
        ).start()

    def _remove_once_drawn(self, client: viser.ClientHandle) -> None:
        try:
            if self.posed.wait(self.WAIT):
                client.get_render(height=24, width=32, timeout=self.WAIT)
        except Exception:  # gone, or never drew: nothing left to tell it
            pass
        note = self.notes.pop(client.client_id, None)
        if note is not None:
            with contextlib.suppress(Exception):
                note.remove()


class Scene:
    """The whole 3D view: the floor, the robot, its paw traces, step regions and the camera."""

    TRACE_PERIOD = 0.1
    """Seconds between redraws of the paw traces (each redraw sends every segment again)."""
    PATH_PERIOD = 1.0
    """Seconds between redraws of the odometry and body paths (minutes of segments each)."""

    def __init__(
        self, server: viser.ViserServer, robot: Robot, rate: float, light: str = "full"
    ) -> None:
        self.server, self.robot = server, robot
        self.lighting = Lighting(server, light)
        self.floor = Floor(server)
        self.view = RobotView(server, robot)
        self.traces = PawTraces(server, rate)
        self.paths = OdometryPaths(server)
        self.regions = StepRegions(server)
        self.camera = FollowCamera(server)
        self.loading = LoadingNote(server)
        self.show_traces = True
        self._traced = self._pathed = 0.0
        self.aim_initial_camera(None)

    def show(self, torso: np.ndarray, joints: np.ndarray) -> None:
        """The robot in this pose (torso x y z, w x y z; twelve joint angles), followed.

        One atomic update: a page applies it whole, and renders once for it.
        """
        now = time.monotonic()
        with self.server.atomic():
            paws = self.view.show(torso, joints)
            if self.show_traces:
                self.traces.add(paws)
                if now - self._traced >= self.TRACE_PERIOD:
                    self._traced = now
                    self.traces.draw()
            if now - self._pathed >= self.PATH_PERIOD:
                self._pathed = now
                self.paths.draw()
            self.regions.follow(torso)
            self.floor.follow(torso)
        self.camera.follow(torso[:3])
        self.loading.posed.set()

    def set_traces(self, on: bool) -> None:
        self.show_traces = on
        self.traces.clear()

    def aim_initial_camera(self, torso) -> None:
        """Where a new page (and viser's Reset View) looks from: behind the robot's left."""
        x, y = (torso or (0.0, 0.0))[:2]
        camera = self.server.initial_camera
        z = 0.5 * self.robot.gait_limits.height[1]
        camera.position = np.array([x, y, z]) + FollowCamera.OFFSET
        camera.look_at = (x, y, z)


def _add_geom(scene, name: str, model: mujoco.MjModel, geom: int, colour) -> None:
    kind = model.geom_type[geom]
    size = model.geom_size[geom]
    pose = {"position": model.geom_pos[geom], "wxyz": model.geom_quat[geom]}
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        scene.add_box(name, dimensions=2 * size, color=colour, **pose)
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        paw = model.geom(geom).name.endswith("paw")
        scene.add_icosphere(
            name, radius=float(size[0]), color=PAW_COLOUR if paw else colour, **pose
        )
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(
            height=2 * float(size[1]), radius=float(size[0]), count=[8, 8]
        )
        scene.add_mesh_simple(name, mesh.vertices, mesh.faces, color=colour, **pose)
    # Other shapes are not in quadgait's models; a new one would simply not be drawn.
