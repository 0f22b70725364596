"""Which gaits does the robot keep, and can it walk them? The robot's gait shelf.

Two kinds: the gaits shipped with quadgait, and those saved on the robot (a folder, one YAML
file each; a saved gait hides a shipped one of the same name). `listing` marks each with
whether this robot can walk it and, if not, why not — computed (`feasibility.walkable`, tens
of ms a gait; by `judge`, which the robot runs in its background process, `link.background`),
kept per file until the file changes, and meant to be called off the control loop.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from quadgait import calibration as calibration_module
from quadgait import gait as gait_module
from quadgait.calibration import Calibration
from quadgait.feasibility import walkable
from quadgait.files import DataFileError
from quadgait.gait import Gait
from quadgait.link import protocol
from quadgait.robots import Robot

log = logging.getLogger("quadgait.robot")


class GaitShelf:
    """The robot's shipped and saved gaits (`folder`: where gaits are saved; None: nowhere).

    `run(function, *arguments)` runs the judgement of each gait (by default here)."""

    def __init__(
        self, robot: Robot, folder: Path | None, run: Callable[..., Any] | None = None
    ) -> None:
        self.robot = robot
        self.folder = folder
        self._run = run or (lambda function, *arguments: function(*arguments))
        self._verdicts: dict[tuple[str, float], dict[str, Any]] = {}
        self._lock = threading.Lock()

    def path(self, name: str) -> Path:
        """Where a gait of this name is saved on the robot."""
        if self.folder is None:
            raise protocol.ProtocolError("not_supported", "this robot keeps no gaits")
        return self.folder / f"{name}.yaml"

    def load(self, name: str) -> Gait:
        """A gait saved on the robot under this name, else the shipped gait of that name."""
        path = self.path(name) if self.folder is not None else None
        if path is not None and path.exists():
            return gait_module.load(path, self.robot)
        return gait_module.resolve(name, self.robot)

    def save(self, gait: Gait, name: str, calibration: Calibration | None = None) -> None:
        """Save the gait under `name`, and its odometry calibration beside it (none: the
        identity, and an old calibration file of that name goes)."""
        path = self.path(name)
        gait_module.save(gait.replace(name=name), path)
        beside = calibration_module.beside(path)
        if calibration is not None and not calibration.is_identity:
            calibration_module.save(calibration.model_copy(update={"gait": name}), beside)
        else:
            beside.unlink(missing_ok=True)

    def calibration(self, name: str) -> Calibration:
        """The odometry calibration kept with the gait of this name (saved, else shipped);
        the identity where there is none. A broken file counts as none (and is logged)."""
        candidates = [gait_module.PRESETS_DIR / f"{name}.yaml"]
        if self.folder is not None and protocol.GAIT_NAME.match(name):
            candidates.insert(0, self.path(name))
        for gait_path in candidates:
            if gait_path.exists():
                beside = calibration_module.beside(gait_path)
                if not beside.exists():
                    break
                try:
                    return calibration_module.load(beside)
                except DataFileError as error:
                    log.warning("ignoring the odometry calibration %s", error)
                break
        return Calibration.identity(self.robot.name, name)

    def saved(self) -> list[Path]:
        if self.folder is None or not self.folder.is_dir():
            return []
        found = gait_module.gait_files(self.folder)
        return [path for path in found if protocol.GAIT_NAME.match(path.stem)]

    @staticmethod
    def shipped() -> list[Path]:
        return gait_module.gait_files()

    def listing(self) -> dict[str, Any]:
        """`saved` and `shipped` names, and `gaits`: each with its source, whether this robot
        can walk it and why not (the `list_gaits` reply)."""
        saved, shipped = self.saved(), self.shipped()
        hidden = {path.stem for path in saved}
        entries = [self._verdict(path, "saved") for path in saved]
        entries += [self._verdict(path, "shipped") for path in shipped if path.stem not in hidden]
        return {
            "saved": [path.stem for path in saved],
            "shipped": [path.stem for path in shipped],
            "gaits": sorted(entries, key=lambda entry: entry["name"]),
        }

    def _verdict(self, path: Path, source: str) -> dict[str, Any]:
        key = (str(path), path.stat().st_mtime)
        with self._lock:
            known = self._verdicts.get(key)
        if known is None:
            known = self._run(judge, self.robot, path)
            with self._lock:
                self._verdicts[key] = known
        return {"name": path.stem, "source": source, **known}


def judge(robot: Robot, path: Path) -> dict[str, Any]:
    """Whether `robot` can walk the gait in the file at `path`, and why not."""
    try:
        verdict = walkable(robot, gait_module.load(path))
        ok, why_not = verdict.ok, verdict.why_not
    except (DataFileError, gait_module.GaitError) as error:  # a broken file on the robot
        ok, why_not = False, f"the file does not load: {error}"
    return {"walkable": ok, "why_not": why_not}
