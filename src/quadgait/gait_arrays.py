"""Where is each paw of N gaits at these phases? Gaits as the arrays a motion frame works on.

`GaitArrays` holds a batch of N gaits (legs fl, fr, rl, rr) in the shapes the motion engine, the
step limits, the simulator and the figures use: periods and power ratios (N,), per-leg phase
offsets, lifts, swing profiles and target leads (N, 4), and the body's posture. Its two
questions are a stroke's ends for given stroke vectors (`stroke_ends`) and where the paw is at a
phase (`progress`, then `stroke.on_stroke`; `paw_positions` does both). A batch may mix swing
shapes: `progress` evaluates each shape on its own rows, the one place that loop is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadgait import stroke
from quadgait.gait import Gait, StepLimit
from quadgait.posture import Posture
from quadgait.robots import Robot


@dataclass(frozen=True)
class GaitArrays:
    """A batch of N gaits as arrays, in the shapes the motion frame uses (legs fl, fr, rl, rr)."""

    gaits: tuple[Gait, ...]
    period: np.ndarray  # (N,) s
    power_ratio: np.ndarray  # (N,)
    offsets: np.ndarray  # (N, 4) phase offsets
    lift: np.ndarray  # (N, 4) m
    shapes: tuple[stroke.Shape, ...]
    posture: Posture
    profile: tuple[np.ndarray, ...]  # the trapezoid's (rise, fall, lead), (N, 4) each
    reach_only: np.ndarray  # (N,) True where the step limit is `StepLimit.REACH`
    lead: np.ndarray  # (N, 4) s, how far each leg's targets lead the gait clock

    @classmethod
    def of(cls, robot: Robot, gaits: Sequence[Gait]) -> GaitArrays:
        gaits = tuple(gaits)

        def column(field: str) -> np.ndarray:
            return np.array([getattr(gait, field) for gait in gaits], dtype=float)

        front_lift, back_lift = column("front_lift"), column("back_lift")
        posture = Posture.of(
            robot,
            column("front_height"),
            column("back_height"),
            np.array([gait.front_foot for gait in gaits]),
            np.array([gait.back_foot for gait in gaits]),
        )
        return cls(
            gaits=gaits,
            period=column("period"),
            power_ratio=column("power_ratio"),
            offsets=np.array([gait.leg_phase_offsets for gait in gaits]),
            lift=np.stack((front_lift, front_lift, back_lift, back_lift), axis=-1),
            shapes=tuple(stroke.Shape(gait.stroke) for gait in gaits),
            posture=posture,
            profile=tuple(
                np.repeat(column(field)[:, None], 4, axis=1)
                for field in ("swing_rise", "swing_fall", "swing_lead")
            ),
            reach_only=np.array([gait.step_limit == StepLimit.REACH for gait in gaits]),
            lead=np.stack([column("front_lead")] * 2 + [column("back_lead")] * 2, axis=-1),
        )

    @property
    def stance_time(self) -> np.ndarray:
        """β · T (N,) s: how long each paw is on the floor per stroke."""
        return self.power_ratio * self.period

    @property
    def centres(self) -> np.ndarray:
        """Stroke centres (N, 4, 2) in the level frame, m."""
        return self.posture.neutral[..., :2]

    @cached_property
    def leg_power_ratio(self) -> np.ndarray:
        """β repeated for each leg (N, 4), contiguous: the motion frame's shape."""
        return np.ascontiguousarray(np.broadcast_to(self.power_ratio[:, None], self.lift.shape))

    @cached_property
    def timing(self) -> stroke.Timing:
        """`leg_power_ratio` as a `stroke.Timing`, made once for every motion frame."""
        return stroke.Timing(self.leg_power_ratio)

    @cached_property
    def shape_groups(self) -> list[tuple[stroke.Shape, np.ndarray]]:
        """Each stroke shape in the batch with the (N,) mask of the gaits that use it."""
        return [
            (shape, np.array([s is shape for s in self.shapes]))
            for shape in dict.fromkeys(self.shapes)
        ]

    def stroke_ends(self, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Landing and leaving positions (N, ..., 4, 3) for stroke vectors (N, ..., 4, 2).

        Each stroke lands half its vector ahead of its centre and leaves half a vector behind,
        on the floor.
        """
        extra = vectors.ndim - 3
        half = np.zeros((*vectors.shape[:-1], 3))
        half[..., :2] = 0.5 * vectors
        neutral = self.posture.neutral[(slice(None),) + (None,) * extra]
        return neutral + half, neutral - half

    def progress(
        self, phase: np.ndarray, step_length: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Where each paw is on its stroke, (along, height) (N, ..., 4), as `stroke.progress`.

        phase (N, ..., 4): leg phases in [0, 1). step_length (N, ..., 4): the horizontal length
        of each stroke's chord, m (None if no gait of the batch has the rectangle stroke).
        Leg phases (N, 4), the motion frame's, take the contiguous arrays and `timing` as they
        are: no indexing, three NumPy calls fewer.
        """
        extra = phase.ndim - 2
        if extra == 0:
            lift, profile, beta = self.lift, self.profile, self.leg_power_ratio
        else:
            per_leg = (slice(None), *(None,) * extra, slice(None))
            lift = self.lift[per_leg]
            profile = tuple(part[per_leg] for part in self.profile)
            beta = self.power_ratio[(slice(None),) + (None,) * (extra + 1)]
        groups = self.shape_groups
        if len(groups) == 1:
            ratio = self.timing if extra == 0 else beta
            return stroke.progress(groups[0][0], phase, step_length, lift, ratio, profile)
        if extra:  # indexing rows needs every argument at the full shape
            full = np.broadcast_shapes(phase.shape, np.shape(step_length))
            phase, lift, beta, *profile = (
                np.broadcast_to(part, full) for part in (phase, lift, beta, *profile)
            )
            if step_length is not None:
                step_length = np.broadcast_to(step_length, full)
        along, height = np.empty(phase.shape), np.empty(phase.shape)
        for shape, rows in groups:
            along[rows], height[rows] = stroke.progress(
                shape,
                phase[rows],
                None if step_length is None else step_length[rows],
                lift[rows],
                beta[rows],
                tuple(part[rows] for part in profile),
            )
        return along, height

    @cached_property
    def _has_rectangle(self) -> bool:
        return stroke.Shape.RECTANGLE in self.shapes

    def paw_positions(
        self, phase: np.ndarray, landing: np.ndarray, leaving: np.ndarray
    ) -> np.ndarray:
        """Level-frame paw positions (N, ..., 4, 3) at leg phases (N, ..., 4) in [0, 1)."""
        step = leaving - landing
        length = np.hypot(step[..., 0], step[..., 1]) if self._has_rectangle else None
        along, height = self.progress(phase, length)
        return stroke.on_stroke(along[..., None], height[..., None], landing, step, stroke.UP)
