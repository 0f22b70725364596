"""Which fixed motions can a person play from the studio, and how does one design a new one?
The Motions tab.

`MotionsTab` plays the robot's shipped motions (its `list_motions` reply) and stops the one in
progress, and shows the robot's own word on it (telemetry's `motion`). Below, a key-pose
editor: twelve joint sliders (degrees, each over its joint's range in the robot file), "Take
the robot's pose" to start from where the joints are, key poses added at a time after the last
one, one changed (its time, between its neighbours', and its joints), deleted, listed; the
draft plays on the robot as a motion file's content (`play_motion` with `motion`), and is
downloaded or loaded as a motion file. The draft can be shown on the 3D robot by kinematics
(`quadgait.studio.draft`): its paws dragged there set the sliders, and its trajectory is scrubbed
or played there without the robot. `MotionDraft` is the editor's model, and
`quadgait.motion.parse` (the one validation layer) checks every motion it makes: a refused one
is said, with the key pose and the field, and nothing is sent.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser
import yaml

from quadgait import motion as motion_module
from quadgait.motion import Interpolation, Motion, MotionError
from quadgait.robots import Robot
from quadgait.studio.draft import DraftView
from quadgait.studio.session import Outbox

NONE_SHIPPED = "(none shipped)"
PHASE_WORDS = {
    "handing_over": "the walk finishes its stride first",
    "holding": "holding its last pose (a walk command walks on)",
    "settling": "fallen, coming to rest",
    "standing": "going to the gait's standing pose",
    "walking": "walking",
}
"""Telemetry's motion phases (`quadgait.conductor.Phase`) in the page's words."""
GAP = (0.2, 5.0, 0.05, 1.0)
"""The "seconds after the last key pose" slider: min, max, step, initial (the first key pose's
time is how long the motion takes to blend in from wherever the joints are)."""


class MotionDraft:
    """The key poses of a motion being designed: (time s, twelve angles rad), by time."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.poses: list[tuple[float, np.ndarray]] = []

    def add(self, after: float, angles: Sequence[float]) -> None:
        """A key pose `after` seconds after the last one (after the start, for the first)."""
        if not (math.isfinite(after) and after > 0):
            raise MotionError(f"a key pose comes a positive time after the last, got {after!r}")
        last = self.poses[-1][0] if self.poses else 0.0
        self.poses.append((round(last + after, 6), np.array(angles, dtype=float)))

    def delete_last(self) -> None:
        if self.poses:
            self.poses.pop()

    def delete(self, index: int) -> None:
        """Key pose `index` (from 0) taken out; the later ones keep their times (`MotionError`
        for one the draft does not have)."""
        if not 0 <= index < len(self.poses):
            raise MotionError(f"no key pose {index + 1}: the motion has {len(self.poses)}")
        del self.poses[index]

    def edit(self, index: int, time: float, angles: Sequence[float]) -> None:
        """Key pose `index` (from 0) moved to `time` s with `angles`: between its neighbours'
        times (`MotionError` otherwise, naming the key pose)."""
        if not 0 <= index < len(self.poses):
            raise MotionError(f"no key pose {index + 1}: the motion has {len(self.poses)}")
        before = self.poses[index - 1][0] if index > 0 else 0.0
        after = self.poses[index + 1][0] if index + 1 < len(self.poses) else math.inf
        if not (math.isfinite(time) and before < time < after):
            bound = f"and {after:g} s" if math.isfinite(after) else "s and later"
            raise MotionError(
                f"key pose {index + 1}: its time must lie between {before:g} {bound}, got {time!r}",
                f"poses.{index}.time",
                index,
            )
        self.poses[index] = (round(float(time), 6), np.array(angles, dtype=float))

    def motion(self, name: str, interpolation: str) -> Motion:
        """The draft as a checked motion for the robot (`MotionError` says what is wrong)."""
        if not self.poses:
            raise MotionError("the motion has no key pose yet: add one first", "poses")
        names = self.robot.joint_names
        data = {
            "name": name.strip() or "custom",
            "robot": self.robot.name,
            "interpolation": interpolation,
            "poses": [
                {
                    "time": time,
                    "joints": {n: round(float(a), 6) for n, a in zip(names, angles, strict=True)},
                }
                for time, angles in self.poses
            ],
        }
        return motion_module.parse(data, self.robot)

    def load(self, motion: Motion) -> None:
        """Replace the draft with a motion's key poses (as joint angles)."""
        angles = motion_module.key_angles(motion, self.robot)
        self.poses = [(pose.time, row) for pose, row in zip(motion.poses, angles, strict=True)]

    def describe(self) -> str:
        if not self.poses:
            return "No key pose yet: set the joints (or take the robot's pose), then add one."
        lines = []
        for index, (time, angles) in enumerate(self.poses):
            if index == 0:
                change = "from wherever the joints are"
            else:
                moved = np.degrees(angles - self.poses[index - 1][1])
                big = np.argsort(-np.abs(moved))[:3]
                names = self.robot.joint_names
                change = (
                    ", ".join(f"{names[j]} {moved[j]:+.0f}°" for j in big if abs(moved[j]) >= 1)
                    or "no joint moves 1° or more"
                )
            lines.append(f"{index + 1}. at **{time:.2f} s**: {change}")
        return "  \n".join(lines)


class MotionsTab:
    """The Motions tab's controls, inside the tab being built (`with tabs.add_tab(...)`).

    `names`: the robot's shipped motions; `joints_now()`: the robot's joint angles (rad, 12) from
    its telemetry, or None; `notify(title, body, colour, seconds)` tells the person something.
    Every control that sends goes through `outbox` actions `play_motion` and `stop_motion`.
    With `scene` and `draw` (the 3D robot's `RobotView.show`), the draft can be shown on the 3D
    robot (`view`, a `DraftView`), standing where `where()` says the robot is (its torso pose);
    `on_switch()` after it is switched on or off.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        robot: Robot,
        names: list[str],
        outbox: Outbox,
        joints_now: Callable[[], Sequence[float] | None],
        notify: Callable[..., None],
        read_only: bool = False,
        scene: viser.SceneApi | None = None,
        draw: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        where: Callable[[], Sequence[float] | None] = lambda: None,
        on_switch: Callable[[], None] = lambda: None,
    ) -> None:
        self.robot, self.outbox, self._joints_now, self._notify = robot, outbox, joints_now, notify
        self._where, self._on_switch = where, on_switch
        self.draft = MotionDraft(robot)
        self.view = (
            DraftView(scene, robot, draw, self.set_leg, notify)
            if scene is not None and draw is not None
            else None
        )
        gui.add_markdown(
            "Fixed motions: the walk finishes its stride, the motion plays, and the robot "
            "stands in its gait's pose after it (walk commands wait until then)."
        )
        self.shipped = gui.add_dropdown(
            "motion", options=names or [NONE_SHIPPED], initial_value=(names or [NONE_SHIPPED])[0]
        )
        self.play_button = gui.add_button("Play motion", icon=viser.Icon.PLAYER_PLAY)
        self.stop_button = gui.add_button(
            "Stop the motion", icon=viser.Icon.PLAYER_STOP, color="red"
        )
        self.status = gui.add_markdown("no motion playing")
        with gui.add_folder("Design a motion", expand_by_default=False):
            self.name = gui.add_text("name", initial_value="my-motion")
            self.interpolation = gui.add_dropdown(
                "between key poses",
                options=[kind.value for kind in Interpolation],
                initial_value=Interpolation.MINIMUM_JERK.value,
            )
            low, high, step, initial = GAP
            self.gap = gui.add_slider(
                "seconds after the last key pose", min=low, max=high, step=step,
                initial_value=initial,
            )  # fmt: skip
            self.take_button = gui.add_button("Take the robot's pose", icon=viser.Icon.MAN)
            self.on_view = gui.add_checkbox(
                "Show on the 3D robot",
                initial_value=False,
                hint="The draft on the 3D robot, by kinematics alone (the robot itself walks on "
                "unseen): drag a paw's arrows to pose its leg; scrub or play the key poses below.",
                disabled=self.view is None,
            )
            self.joints: list[viser.GuiInputHandle] = []
            with gui.add_folder("Joints, degrees", expand_by_default=True):
                for leg in robot.legs.values():
                    for joint in leg.joints:
                        lower, upper = math.degrees(joint.lower), math.degrees(joint.upper)
                        start = min(max(0.0, lower), upper)
                        slider = gui.add_slider(
                            joint.name,
                            min=round(lower, 1),
                            max=round(upper, 1),
                            step=0.5,
                            initial_value=round(start, 1),
                        )
                        self.joints.append(slider)
            self.add_button = gui.add_button("Add key pose", icon=viser.Icon.PLUS)
            self.delete_button = gui.add_button("Delete the last key pose", icon=viser.Icon.TRASH)
            self.poses = gui.add_markdown(self.draft.describe())
            with gui.add_folder("Change a key pose", expand_by_default=False):
                self.chosen = gui.add_number("key pose", initial_value=1, min=1, step=1)
                self.chosen_time = gui.add_number(
                    "its time s", initial_value=1.0, min=0.01, step=0.05
                )
                show = gui.add_button("Show it on the sliders")
                replace = gui.add_button("Set it to the sliders and this time")
                remove = gui.add_button("Delete this key pose", icon=viser.Icon.TRASH)
            with gui.add_folder("Preview on the 3D robot", expand_by_default=False):
                self.preview_time = gui.add_slider(
                    "time s", min=0.0, max=1.0, step=0.01, initial_value=0.0,
                    hint="The draft as the robot would play it from its joints now (slowed "
                    "where a joint would be too fast), at this time.",
                )  # fmt: skip
                self.preview_play = gui.add_button(
                    "Play on the 3D robot", icon=viser.Icon.PLAYER_PLAY
                )
            self.play_draft = gui.add_button(
                "Play this motion on the robot", icon=viser.Icon.KEYFRAMES
            )
            download = gui.add_button("Download motion file", icon=viser.Icon.DOWNLOAD)
            self.upload = gui.add_upload_button(
                "Load motion file", icon=viser.Icon.UPLOAD, mime_type=".yaml,.yml"
            )
        self.play_button.on_click(lambda _: self._play_shipped())
        self.stop_button.on_click(lambda _: self.outbox.put(action=("stop_motion", None)))
        self.take_button.on_click(lambda _: self.take_pose())
        self.add_button.on_click(lambda _: self.add_pose())
        self.delete_button.on_click(lambda _: self._delete())
        show.on_click(lambda _: self.show_chosen())
        replace.on_click(lambda _: self.replace_chosen())
        remove.on_click(lambda _: self.delete_chosen())
        self.play_draft.on_click(lambda _: self.play_draft_motion())
        self.on_view.on_update(lambda _: self.show_on_view(self.on_view.value))
        for slider in self.joints:
            slider.on_update(lambda _: self._redraw())
        # A person's move of the time slider scrubs; the studio's own (following a draft as it
        # plays, `_follow`) comes without a client and does not.
        self.preview_time.on_update(
            lambda event: event.client is None or self.scrub(self.preview_time.value)
        )
        self.preview_play.on_click(lambda _: self.play_on_view())
        download.on_click(self._download)
        self.upload.on_upload(lambda _: self._load(self.upload.value))
        if read_only:
            for control in (self.play_button, self.stop_button, self.play_draft, self.take_button):
                control.disabled = True

    # -- playing ---------------------------------------------------------------------------------

    def set_names(self, names: list[str]) -> None:
        self.shipped.options = names or [NONE_SHIPPED]
        if self.shipped.value not in self.shipped.options:
            self.shipped.value = self.shipped.options[0]

    def _play_shipped(self) -> None:
        if self.shipped.value == NONE_SHIPPED:
            self._notify("No motion to play", "The robot ships no motion.", "orange", 5.0)
            return
        self.outbox.put(action=("play_motion", {"name": self.shipped.value}))

    def play_draft_motion(self) -> None:
        motion = self._checked()
        if motion is not None:
            self.outbox.put(action=("play_motion", {"motion": motion.model_dump(mode="json")}))

    def show(self, status: dict[str, Any] | None) -> None:
        """The robot's word on its motion (telemetry's `motion`)."""
        if status is None:
            text = "no motion playing"
        else:
            phase = status.get("phase", "")
            doing = PHASE_WORDS.get(phase, phase)
            if phase == "playing":
                doing = f"playing, {status.get('progress', 0.0):.0%}"
            elif phase == "getting_up":
                doing = f"getting up (attempt {status.get('attempts', 1)})"
            ended = " · played to its end" if status.get("done") else ""
            text = f"**{status.get('name', '?')}**: {doing}{ended}"
        if self.status.content != text:
            self.status.content = text

    # -- designing -------------------------------------------------------------------------------

    def take_pose(self) -> None:
        """Set the joint sliders to the robot's joints now."""
        angles = self._joints_now()
        if angles is None:
            self._notify("No pose yet", "The robot has not said where its joints are.", "orange")
            return
        self._set_sliders(self.joints, angles)

    @staticmethod
    def _set_sliders(sliders: Sequence[viser.GuiInputHandle], angles: Sequence[float]) -> None:
        """Joint sliders to these angles (rad), clamped to their ranges, to their 0.1°."""
        for slider, angle in zip(sliders, angles, strict=True):
            slider.value = round(min(max(math.degrees(angle), slider.min), slider.max), 1)

    def slider_angles(self) -> np.ndarray:
        return np.radians([slider.value for slider in self.joints])

    def add_pose(self) -> None:
        self.draft.add(float(self.gap.value), self.slider_angles())
        self.poses.content = self.draft.describe()

    def show_chosen(self) -> None:
        """The chosen key pose on the joint sliders and its time in the box."""
        index = int(self.chosen.value) - 1
        if not 0 <= index < len(self.draft.poses):
            self._notify("No such key pose", f"The motion has {len(self.draft.poses)}.", "orange")
            return
        time, angles = self.draft.poses[index]
        self.chosen_time.value = time
        self._set_sliders(self.joints, angles)

    # -- the draft on the 3D robot ----------------------------------------------------------------

    def show_on_view(self, on: bool) -> None:
        """The draft on the 3D robot (the sliders' pose), or the robot itself again."""
        if self.view is None:
            return
        self.view.switch(on, self.slider_angles(), self._where())
        if self.on_view.value != on:
            self.on_view.value = on
        self._on_switch()

    def set_leg(self, index: int, angles: Sequence[float]) -> None:
        """A leg's three sliders to these angles (rad), as a paw dragged on the 3D robot sets."""
        self._set_sliders(self.joints[3 * index : 3 * index + 3], angles)

    def _redraw(self) -> None:
        if self.view is not None and self.view.on and not self.view.playing:
            self.view.show(self.slider_angles())

    def _trajectory(self) -> motion_module.Trajectory | None:
        """The draft as the robot would play it from its joints now (or its first key pose)."""
        motion = self._checked()
        if motion is None:
            return None
        start = self._joints_now()
        if start is None:
            start = self.draft.poses[0][1]
        trajectory = motion_module.plan(self.robot, motion, np.asarray(start)).trajectory
        self.preview_time.max = max(round(trajectory.duration, 2), 0.01)
        return trajectory

    def _on_view(self) -> motion_module.Trajectory | None:
        """The draft's trajectory, with the 3D robot switched on to show it; None (said) if
        there is no view or no playable draft."""
        if self.view is None:
            return None
        trajectory = self._trajectory()
        if trajectory is not None and not self.view.on:
            self.show_on_view(True)
        return trajectory

    def scrub(self, at: float) -> None:
        """The draft's pose at `at` s on the 3D robot (switched on if it was not)."""
        trajectory = self._on_view()
        if trajectory is not None:
            self.view.scrub(trajectory, at)

    def play_on_view(self) -> None:
        """Play the draft on the 3D robot in real time, without the robot."""
        trajectory = self._on_view()
        if trajectory is not None:
            self.view.play(trajectory, at=self._follow)

    def _follow(self, at: float) -> None:
        """The time slider where the draft playing is."""
        self.preview_time.value = min(round(at, 2), self.preview_time.max)

    def replace_chosen(self) -> None:
        try:
            index = int(self.chosen.value) - 1
            self.draft.edit(index, float(self.chosen_time.value), self.slider_angles())
        except MotionError as error:
            self._notify("The key pose was not changed", str(error), "red", 10.0)
            return
        self.poses.content = self.draft.describe()

    def delete_chosen(self) -> None:
        try:
            self.draft.delete(int(self.chosen.value) - 1)
        except MotionError as error:
            self._notify("No key pose was deleted", str(error), "orange", 10.0)
            return
        self.poses.content = self.draft.describe()

    def _delete(self) -> None:
        self.draft.delete_last()
        self.poses.content = self.draft.describe()

    def _checked(self) -> Motion | None:
        try:
            return self.draft.motion(self.name.value, self.interpolation.value)
        except MotionError as error:
            self._notify("This motion cannot be played", str(error), "red", 10.0)
            return None

    def _download(self, event) -> None:
        motion = self._checked()
        if motion is not None:
            event.client.send_file_download(
                f"{motion.name}.yaml", motion.to_yaml().encode(), save_immediately=True
            )

    def _load(self, file) -> None:
        try:
            data = yaml.safe_load(file.content.decode("utf-8"))
            motion = motion_module.parse(data, self.robot)
            self.draft.load(motion)
        except (yaml.YAMLError, UnicodeDecodeError, MotionError) as error:
            self._notify(f"{file.name} is not a motion file for this robot", str(error), "red")
            return
        self.name.value = motion.name
        self.interpolation.value = motion.interpolation.value
        self.poses.content = self.draft.describe()
