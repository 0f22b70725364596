"""How does the body really move for a walk command? The odometry's calibration (paper §8).

Dead reckoning of the command goes wrong whenever the gait, the robot or the floor changes: a
trot commanded at 0.1 m/s may make 0.05 m/s and turn a little. A `Calibration` maps the applied
walk command (vx, vy, wz) to the velocity the body really makes, fitted from simulated trials
(`quadgait calibrate`) of one gait on one robot and floor:

* ``affine``:    velocity = A · command + b (3 × 4 coefficients);
* ``quadratic``: the affine terms plus vx², vy², wz², vx·vy, vx·wz, vy·wz (3 × 10), for a body
  whose response bends at large commands.

The identity (A = I, b = 0) is plain dead reckoning. A calibration file sits beside its gait
file (`trot.yaml` → `trot.calibration.yaml`), and the robot loads it with the gait.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Literal

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, field_validator

from quadgait.files import (
    DataFileError,
    describe_validation_error,
    dump_yaml,
    read_yaml,
    write_atomically,
)

MODELS = ("affine", "quadratic")
FEATURES = {
    "affine": ("vx", "vy", "wz", "1"),
    "quadratic": ("vx", "vy", "wz", "1", "vx²", "vy²", "wz²", "vx·vy", "vx·wz", "vy·wz"),
}
"""Each model's terms, in the order of a coefficient row."""
COEFFICIENT_BOUND = 100.0
"""Largest magnitude of a coefficient: far beyond any body (a gain of 100, an offset of 100 m/s)."""
SUFFIX = ".calibration.yaml"


class CalibrationError(ValueError):
    """A calibration the robot refuses; `field` names the offending field."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class Calibration(BaseModel):
    """A fitted map from applied walk command to the body's velocity (SI units).

    ``coefficients`` holds three rows — vx, vy, wz of the body — over the model's `FEATURES`.
    The rest says where it came from: the robot, the gait, the robot variation's seed and floor
    friction, how many trials it was fitted on.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    model: Literal["affine", "quadratic"] = "affine"
    coefficients: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]] = Field(
        description="3 rows (vx, vy, wz) × the model's features"
    )
    robot: str = ""
    gait: str = ""
    variation: int | None = None
    floor_friction: float | None = None
    trials: int = Field(0, ge=0)

    @field_validator("coefficients")
    @classmethod
    def _finite_bounded_and_the_models_width(
        cls, rows: tuple[tuple[float, ...], ...], info: pydantic.ValidationInfo
    ) -> tuple:
        model = info.data.get("model", "affine")
        width = len(FEATURES[model])
        for i, row in enumerate(rows):
            if len(row) != width:
                raise ValueError(
                    f"coefficients[{i}] has {len(row)} values; the {model} model takes "
                    f"{width} ({', '.join(FEATURES[model])})"
                )
            for j, value in enumerate(row):
                if not (math.isfinite(value) and abs(value) <= COEFFICIENT_BOUND):
                    raise ValueError(
                        f"coefficients[{i}][{j}] = {value!r} must be finite, within "
                        f"±{COEFFICIENT_BOUND:g}"
                    )
        return rows

    @classmethod
    def identity(cls, robot: str = "", gait: str = "") -> Calibration:
        """Plain dead reckoning: the body makes what is commanded."""
        return cls(coefficients=tuple(tuple(row) for row in np.eye(3, 4)), robot=robot, gait=gait)

    @property
    def is_identity(self) -> bool:
        return self.model == "affine" and np.array_equal(self.matrix, np.eye(3, 4))

    @property
    def matrix(self) -> np.ndarray:
        return np.array(self.coefficients, dtype=float)

    def velocity(self, command: np.ndarray) -> np.ndarray:
        """The body's velocity (..., 3) for applied commands (..., 3)."""
        return features(np.asarray(command, dtype=float), self.model) @ self.matrix.T


def features(command: np.ndarray, model: str) -> np.ndarray:
    """The model's terms (..., F) of commands (..., 3), in `FEATURES` order."""
    vx, vy, wz = command[..., 0], command[..., 1], command[..., 2]
    terms = [vx, vy, wz, np.ones_like(vx)]
    if model == "quadratic":
        terms += [vx * vx, vy * vy, wz * wz, vx * vy, vx * wz, vy * wz]
    return np.stack(terms, axis=-1)


def fit(
    commands: np.ndarray, velocities: np.ndarray, model: str = "affine", **about
) -> Calibration:
    """The least-squares calibration of `model` from trials: applied commands (N, 3) and the
    velocities measured on the body (N, 3). A little ridge (1e-6) keeps a term no trial
    excites (say, sideways for a forward-only gait) near zero. `about`: the provenance fields."""
    if model not in MODELS:
        raise CalibrationError(f"model must be one of {', '.join(MODELS)}, got {model!r}", "model")
    terms = features(np.asarray(commands, dtype=float), model)
    velocities = np.asarray(velocities, dtype=float)
    if len(terms) < terms.shape[1]:
        raise CalibrationError(
            f"the {model} model needs at least {terms.shape[1]} trials, got {len(terms)}",
            "trials",
        )
    # Ridge toward the identity: a term the trials do not excite keeps its dead-reckoning value.
    prior = np.zeros((terms.shape[1], 3))
    prior[:3] = np.eye(3)
    ridge = 1e-6 * np.eye(terms.shape[1])
    solution = np.linalg.solve(terms.T @ terms + ridge, terms.T @ velocities + ridge @ prior)
    rows = tuple(tuple(float(v) for v in row) for row in solution.T)
    return parse({"model": model, "coefficients": rows, "trials": len(terms), **about})


def parse(data: object) -> Calibration:
    """The one validation of a calibration (files, protocol): raises `CalibrationError` naming
    the first offending field and what it allows."""
    if isinstance(data, Calibration):
        return data
    if not isinstance(data, dict):
        raise CalibrationError(
            f"a calibration is a mapping of fields, got {type(data).__name__}", "calibration"
        )
    try:
        return Calibration.model_validate(data)
    except pydantic.ValidationError as error:
        location = error.errors()[0]["loc"]
        field = ".".join(str(part) for part in location) if location else "calibration"
        raise CalibrationError(
            "invalid calibration:\n" + describe_validation_error(error, "  "), field
        ) from None


def beside(gait_path: str | os.PathLike[str]) -> Path:
    """Where the calibration of a gait file lives: `trot.yaml` -> `trot.calibration.yaml`."""
    path = Path(gait_path)
    return path.with_name(path.name.removesuffix(".yaml") + SUFFIX)


def load(path: str | os.PathLike[str]) -> Calibration:
    try:
        return parse(read_yaml(path))
    except CalibrationError as error:
        raise DataFileError(f"{path}: {error}") from None


def save(calibration: Calibration, path: str | os.PathLike[str]) -> None:
    """Write atomically (a temporary file, then rename)."""
    header = "quadgait odometry calibration: body velocity = coefficients · features(command)"
    write_atomically(path, dump_yaml(calibration.model_dump(mode="json"), header))
