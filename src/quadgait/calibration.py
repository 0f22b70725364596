"""How does the body really move for a walk command? The odometry's calibration (paper §8).

Dead reckoning of the command goes wrong whenever the gait, the robot or the floor changes: a
trot commanded at 0.1 m/s may make 0.05 m/s and turn a little. A `Calibration` maps the applied
walk command (vx, vy, wz) to the velocity the body really makes, fitted from simulated trials
(`quadgait calibrate`) of one gait on one robot and floor:

* ``affine``:    velocity = A · command + b (3 × 4 coefficients);
* ``quadratic``: the affine terms plus vx², vy², wz², vx·vy, vx·wz, vy·wz (3 × 10), for a body
  whose response bends at large commands;
* ``kernel``:    the affine map plus a Gaussian-kernel ridge regression of what it misses,
  centred on the fitting trials' commands (`Kernel`): the body's response is not one smooth
  bend but interacting ones (a sideways step turns a forward walk), which a fixed set of
  terms does not follow.

The identity (A = I, b = 0) is plain dead reckoning. A calibration file sits beside its gait
file (`trot.yaml` → `trot.calibration.yaml`), and the robot loads it with the gait.
"""

from __future__ import annotations

import math
import os
from functools import cached_property
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import pydantic
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator

from quadgait.files import (
    DataFileError,
    describe_validation_error,
    dump_yaml,
    read_yaml,
    write_atomically,
)

MODELS = ("affine", "quadratic", "kernel")
FEATURES = {
    "affine": ("vx", "vy", "wz", "1"),
    "quadratic": ("vx", "vy", "wz", "1", "vx²", "vy²", "wz²", "vx·vy", "vx·wz", "vy·wz"),
    "kernel": ("vx", "vy", "wz", "1"),
}
"""Each model's terms, in the order of a coefficient row (the kernel model's affine part)."""
COEFFICIENT_BOUND = 100.0
"""Largest magnitude of a coefficient: far beyond any body (a gain of 100, an offset of 100 m/s)."""
SUFFIX = ".calibration.yaml"


class CalibrationError(ValueError):
    """A calibration the robot refuses; `field` names the offending field."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


def _bounded(value: float) -> float:
    if not (math.isfinite(value) and abs(value) <= COEFFICIENT_BOUND):
        raise ValueError(f"must be finite, within ±{COEFFICIENT_BOUND:g}")
    return value


def _positive(value: float) -> float:
    if not (math.isfinite(value) and 0 < value <= COEFFICIENT_BOUND):
        raise ValueError(f"must be positive, at most {COEFFICIENT_BOUND:g}")
    return value


Bounded = Annotated[float, AfterValidator(_bounded)]
Triple = tuple[Bounded, Bounded, Bounded]


class Kernel(BaseModel):
    """What the affine map misses, as a sum of Gaussian bumps over command space:

        correction(c) = Σ_i weights_i · exp(−|(c − centres_i) / scales|² / (2 length_scale²))

    ``centres`` are the fitting trials' applied commands (m/s, m/s, rad/s), ``weights`` the
    velocity each adds (m/s, m/s, rad/s), ``scales`` the command axes' units (the largest
    command along each axis alone), so that ``length_scale`` is a share of the step-limit
    region; ``ridge`` is the regularisation it was fitted with (for the record).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    length_scale: float = Field(gt=0, le=COEFFICIENT_BOUND)
    ridge: float = Field(ge=0, le=COEFFICIENT_BOUND)
    scales: tuple[
        Annotated[float, AfterValidator(_positive)],
        Annotated[float, AfterValidator(_positive)],
        Annotated[float, AfterValidator(_positive)],
    ]
    centres: tuple[Triple, ...] = Field(min_length=1)
    weights: tuple[Triple, ...]

    @model_validator(mode="after")
    def _one_weight_per_centre(self) -> Kernel:
        if len(self.weights) != len(self.centres):
            raise ValueError(
                f"{len(self.weights)} weights for {len(self.centres)} centres: one per centre"
            )
        return self

    @cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centres scaled, weights, scales) as arrays, made once: the control loop asks often."""
        scales = np.array(self.scales)
        return np.array(self.centres) / scales, np.array(self.weights), scales

    def correction(self, command: np.ndarray) -> np.ndarray:
        """The velocity (..., 3) the bumps add at commands (..., 3)."""
        centres, weights, scales = self._arrays
        offsets = command[..., None, :] / scales - centres  # (..., M, 3)
        bumps = np.exp(-0.5 * (offsets**2).sum(axis=-1) / self.length_scale**2)
        return bumps @ weights


class Calibration(BaseModel):
    """A fitted map from applied walk command to the body's velocity (SI units).

    ``coefficients`` holds three rows — vx, vy, wz of the body — over the model's `FEATURES`;
    the ``kernel`` model adds its `Kernel` (required there, refused elsewhere). The rest says
    where it came from: the robot, the gait, the robot variation's seed and floor friction, how
    many trials it was fitted on.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    model: Literal["affine", "quadratic", "kernel"] = "affine"
    coefficients: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]] = Field(
        description="3 rows (vx, vy, wz) × the model's features"
    )
    kernel: Kernel | None = Field(None, validate_default=True)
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

    @field_validator("kernel")
    @classmethod
    def _a_kernel_for_the_kernel_model_only(
        cls, kernel: Kernel | None, info: pydantic.ValidationInfo
    ) -> Kernel | None:
        model = info.data.get("model")
        if model == "kernel" and kernel is None:
            raise ValueError("the kernel model needs its kernel (centres, weights, scales, ...)")
        if model in ("affine", "quadratic") and kernel is not None:
            raise ValueError(f"the {model} model takes no kernel; drop it or use model: kernel")
        return kernel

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
        """The body's velocity (..., 3) for applied commands (..., 3); zero for a zero command,
        at which the motion engine rests the legs and the body stands (`quadgait.engine`),
        whatever drift the model's constant term learned from steps."""
        command = np.asarray(command, dtype=float)
        velocity = features(command, self.model) @ self.matrix.T
        if self.kernel is not None:
            velocity = velocity + self.kernel.correction(command)
        standing = np.all(command == 0.0, axis=-1)
        if np.any(standing):
            velocity = np.where(standing[..., None], 0.0, velocity)
        return velocity


def features(command: np.ndarray, model: str) -> np.ndarray:
    """The model's terms (..., F) of commands (..., 3), in `FEATURES` order."""
    vx, vy, wz = command[..., 0], command[..., 1], command[..., 2]
    terms = [vx, vy, wz, np.ones_like(vx)]
    if model == "quadratic":
        terms += [vx * vx, vy * vy, wz * wz, vx * vy, vx * wz, vy * wz]
    return np.stack(terms, axis=-1)


def fit(
    commands: np.ndarray,
    velocities: np.ndarray,
    model: str = "affine",
    length_scale: float = 0.3,
    ridge: float = 1e-2,
    scales: tuple[float, float, float] | None = None,
    **about,
) -> Calibration:
    """The least-squares calibration of `model` from trials: applied commands (N, 3) and the
    velocities measured on the body (N, 3). A little ridge (1e-6) keeps a term no trial
    excites (say, sideways for a forward-only gait) near zero. `about`: the provenance fields.

    The kernel model fits the affine map first, then a Gaussian-kernel ridge regression of its
    residuals: `length_scale` (a share of `scales`, by default the trials' largest command on
    each axis) and `ridge` (λ, against the kernel's unit diagonal) set how smooth it is.
    """
    if model not in MODELS:
        raise CalibrationError(f"model must be one of {', '.join(MODELS)}, got {model!r}", "model")
    commands = np.asarray(commands, dtype=float).reshape(-1, 3)
    velocities = np.asarray(velocities, dtype=float).reshape(-1, 3)
    terms = features(commands, model)
    if len(terms) < terms.shape[1]:
        raise CalibrationError(
            f"the {model} model needs at least {terms.shape[1]} trials, got {len(terms)}",
            "trials",
        )
    # Ridge toward the identity: a term the trials do not excite keeps its dead-reckoning value.
    prior = np.zeros((terms.shape[1], 3))
    prior[:3] = np.eye(3)
    small = 1e-6 * np.eye(terms.shape[1])
    solution = np.linalg.solve(terms.T @ terms + small, terms.T @ velocities + small @ prior)
    fields = {"model": model, "coefficients": _rows(solution.T), "trials": len(terms), **about}
    if model == "kernel":
        residuals = velocities - terms @ solution
        fields["kernel"] = _kernel(commands, residuals, length_scale, ridge, scales)
    return parse(fields)


def _kernel(
    commands: np.ndarray,
    residuals: np.ndarray,
    length_scale: float,
    ridge: float,
    scales: tuple[float, float, float] | None,
) -> dict:
    """The kernel ridge regression of the residuals: weights = (K + λI)⁻¹ · residuals."""
    if scales is None:
        largest = np.abs(commands).max(axis=0)
        scales = tuple(float(s) if s > 0 else 1.0 for s in largest)  # an axis never moved: any
    scaled = commands / np.asarray(scales)
    distances = ((scaled[:, None, :] - scaled[None, :, :]) ** 2).sum(axis=-1)
    gram = np.exp(-0.5 * distances / length_scale**2)
    weights = np.linalg.solve(gram + ridge * np.eye(len(commands)), residuals)
    return {
        "length_scale": length_scale,
        "ridge": ridge,
        "scales": tuple(float(s) for s in scales),
        "centres": _rows(commands),
        "weights": _rows(weights),
    }


def _rows(array: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in array)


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
    if calibration.kernel is not None:
        header += "\n+ Σ weights · exp(−|(command − centres) / scales|² / (2 length_scale²))"
    data = calibration.model_dump(mode="json", exclude=None if calibration.kernel else {"kernel"})
    write_atomically(path, dump_yaml(data, header))
