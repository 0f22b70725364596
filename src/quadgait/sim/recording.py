"""What did a run do, frame by frame? The recording of a simulated walk, and its file.

A `Recording` holds one run's time series, as `quadgait walk --record` writes them and
`quadgait walk --video`, the MJCF replay and the tests read them back. Its file by the path's
suffix: `.mcap` (`quadgait.record`: Foxglove opens it, `quadgait replay --physics` re-simulates
it) or `.npz` (NumPy's).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgait import robots
from quadgait.calibration import Calibration
from quadgait.gait import Gait
from quadgait.odometry import Odometry
from quadgait.record import Recorder
from quadgait.sim.floor import Floor
from quadgait.sim.model import Variation
from quadgait.sim.servo import controls_for


@dataclass
class Recording:
    """Time series of one run: time (T,), torso pose (T, 7: x y z, quaternion w x y z),
    joint positions and joint targets (T, 12), and the physics settings it ran with (time step,
    s; floor friction), so that a replay can use the same.

    A simulated run (`quadgait.sim.run`) also keeps, per motion frame: joint speeds (rad/s)
    and torques (N·m) of the frame's last physics step, the paws' lowest points (T, 4, 3, m,
    world), whether each bears load (T, 4), the commanded and applied walk commands (T, 3) and
    their scale (T,), the frame's compute time (s; the whole batch's), and the robot's name,
    the motion frame (s), the gait and the `Variation`.
    """

    time: np.ndarray
    torso: np.ndarray
    joints: np.ndarray
    targets: np.ndarray
    timestep: float | None = None
    floor_friction: float | None = None
    speeds: np.ndarray | None = None
    torques: np.ndarray | None = None
    paws: np.ndarray | None = None
    contacts: np.ndarray | None = None
    commanded: np.ndarray | None = None
    applied: np.ndarray | None = None
    scale: np.ndarray | None = None
    compute: np.ndarray | None = None
    robot: str | None = None
    frame: float | None = None
    gait: Gait | None = None
    variation: Variation | None = None

    def save(
        self,
        path: str | os.PathLike[str],
        joint_names: Sequence[str],
        source: str = "quadgait walk",
        calibration: Calibration | None = None,
    ) -> None:
        """Write the recording: `.mcap` (see `save_mcap`), anything else an .npz."""
        if os.fspath(path).endswith(".mcap"):
            self.save_mcap(path, joint_names, source, calibration)
        else:
            self.save_npz(path, joint_names)

    def save_npz(self, path: str | os.PathLike[str], joint_names: Sequence[str]) -> None:
        """Write an .npz atomically (temporary file, then rename)."""
        path = os.fspath(path)
        temporary = f"{path}.partial.npz"
        np.savez_compressed(
            temporary,
            time=self.time,
            torso=self.torso,
            joints=self.joints,
            targets=self.targets,
            joint_names=np.array(joint_names),
            timestep=np.nan if self.timestep is None else self.timestep,
            floor_friction=np.nan if self.floor_friction is None else self.floor_friction,
            **self._controls(),
        )
        os.replace(temporary, path)

    def _controls(self) -> dict[str, np.ndarray]:
        """A simulated run's servo controls at every physics step (`servo.controls_for`):
        `controls` (T − 1, steps per frame, 12); empty for a run without its robot's name."""
        if self.robot is None or self.frame is None or self.timestep is None:
            return {}
        robot = robots.load(self.robot)
        variation = self.variation or Variation()
        substeps = round(self.frame / self.timestep)
        latency, lead = variation.latency_frames(robot), variation.lead(robot)
        return {"controls": controls_for(self.targets, latency, lead, self.frame, substeps)}

    def save_mcap(
        self,
        path: str | os.PathLike[str],
        joint_names: Sequence[str],
        source: str = "quadgait walk",
        calibration: Calibration | None = None,
    ) -> None:
        """Write an MCAP recording (`quadgait.record`) of a simulated run, with its model
        settings for `quadgait replay --physics`. The odometry is the applied command's dead
        reckoning through `calibration` (the identity if None). Raises `RecordingError`."""
        if self.robot is None or self.frame is None:
            raise ValueError("only a simulated run's recording (quadgait.sim.run) has an MCAP form")
        recorder = Recorder(path, joint_names, self.settings(source), blocking=True)
        if self.gait is not None:
            recorder.gait(0.0, self.gait, source)
        odometry = Odometry(calibration)
        pose = odometry.pose
        controls = self._controls().get("controls")  # row t - 1: the frame ending at row t
        for index, time in enumerate(self.time.tolist()):
            if index:
                pose = odometry.step(self.applied[index], self.frame)
            recorder.frame(
                time,
                self.joints[index],
                self.targets[index],
                speeds=_row(self.speeds, index),
                torques=_row(self.torques, index),
                torso=self.torso[index],
                odometry=pose,
                paws=_row(self.paws, index),
                contacts=_row(self.contacts, index),
                commanded=_row(self.commanded, index),
                applied=_row(self.applied, index),
                scale=None if self.scale is None else float(self.scale[index]),
                index=index,
                compute=None if self.compute is None else float(self.compute[index]),
                controls=None if controls is None or not index else controls[index - 1],
            )
        summary = recorder.close()
        if summary.error is not None:
            raise summary.error

    def settings(self, source: str) -> dict[str, Any]:
        """The model settings a physics replay needs (`quadgait.record`'s metadata)."""
        return {
            "robot": self.robot,
            "frame": self.frame,
            "timestep": self.timestep,
            "floor_friction": self.floor_friction,
            "variation": variation_settings(self.variation or Variation()),
            "source": source,
        }


def _row(array: np.ndarray | None, index: int) -> np.ndarray | None:
    return None if array is None else array[index]


def variation_settings(variation: Variation) -> dict[str, Any]:
    """A `Variation` as JSON-ready settings (its `extra` labels left out)."""
    settings = dataclasses.asdict(variation)
    settings.pop("extra", None)
    return settings


def variation_from(settings: dict[str, Any] | None) -> Variation:
    """The `Variation` of `variation_settings` (lists back to tuples); the nominal if None."""
    if not settings:
        return Variation()
    known = {f.name for f in dataclasses.fields(Variation)} - {"extra"}
    unknown = set(settings) - known
    if unknown:
        raise ValueError(f"unknown robot variation settings: {', '.join(sorted(unknown))}")
    tuples = {key: tuple(value) for key, value in settings.items() if isinstance(value, list)}
    floor = settings.get("floor")
    floors = {"floor": Floor(**floor)} if isinstance(floor, dict) else {}
    return Variation(**{**settings, **tuples, **floors})
