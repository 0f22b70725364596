"""What did a run do, frame by frame? The recording of a simulated walk, and its file.

A `Recording` holds one run's time series, as `quadgait walk --record` writes them and
`quadgait walk --video`, the MJCF replay and the tests read them back.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass
class Recording:
    """Time series of one run: time (T,), torso pose (T, 7: x y z, quaternion w x y z),
    joint positions and joint targets (T, 12), and the physics settings it ran with (time step,
    s; floor friction), so that a replay can use the same."""

    time: np.ndarray
    torso: np.ndarray
    joints: np.ndarray
    targets: np.ndarray
    timestep: float | None = None
    floor_friction: float | None = None

    def save(self, path: str | os.PathLike[str], joint_names: Sequence[str]) -> None:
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
        )
        os.replace(temporary, path)
