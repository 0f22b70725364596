"""Which conditions must a speed hold across to count? The robust set, and the verification's.

A search exploits any flaw of a simulation: one lucky physics time step, one servo estimate, a
paw dragging on a perfectly flat, perfectly known floor. So a speed counts only as the worst
over a set of conditions, each a physics time step, a floor friction, a floor (flat, or uneven
with edges: `quadgait.sim.floor`) and servos that are not exactly the model (gains scaled,
latency a frame more or less). The factors are not crossed in full (that would be hundreds of
runs a trial); each condition takes a different corner of them, so that every level of every
factor is met at least once:

- time steps 2 and 1 ms (search), 0.5 ms too (verification);
- floor frictions 0.6 to 1.2;
- floors flat, with bumps, with ridges and steps 2–4 mm high (carpet seams, field lines,
  cables: what a dragging paw catches on), mixed; a new floor for each run's seed;
- servo gains kp and kd each ±30%, latency ±1 frame.

`ROBUST_CONDITIONS` is the set that `quadgait walk --robust`, the tuner's trials and
`calibrate`'s verification walk; `VERIFY_CONDITIONS` the tuner's verification, which the search
never sees (other frictions, floors, time steps, servo corners).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from quadgait.robots import Robot
from quadgait.sim.floor import Floor
from quadgait.sim.model import Variation

FLOOR_SIZE = 6.0
"""The uneven floors' patch, m a side: 8 s at 0.35 m/s from the origin, in any direction, stays
on it; a faster run walks on copies of it (`quadgait.sim.floor.Floor.covering`)."""
FLOOR_CELL = 0.0025
"""Their grid, m: a 10 mm ridge spans 4 cells and its edges rise over one, steeper (39° at
2 mm) than the line along which a 14 mm paw meets an edge's corner (31°), so that a paw
catches the corner as it would a real edge instead of pushing up a ramp (at 4 mm cells the
edge leans 27°). 5.8 M points, 23 MB a model, compiled in about 0.1 s; walking on it costs
2.7–3× the plane."""


FLAT_SPOT = 0.15
"""The least radius of the flat spot an uneven floor leaves at the origin, m (`Floor`'s)."""
FLAT_MARGIN = 0.04
"""Flat floor beyond the standing paws' edges, m."""


def flat_spot(robot: Robot) -> float:
    """The radius of the flat spot a robot stands up on, m: its standing paws (under the hips,
    the abductors' offset out) and `FLAT_MARGIN` beyond them, at least `FLAT_SPOT`. The
    ERS-210 (paws 0.107 m out at most) keeps 0.15 m; the Go1 (0.247 m) gets 0.287 m: on the
    0.15 m spot its paws stood on the ridges and bumps, and at a zero command it crept 13-14 mm
    in 60 s (issue 19)."""
    out = max(
        float(np.hypot(leg.shoulder[0], abs(leg.shoulder[1]) + leg.l1))
        for leg in robot.legs.values()
    )
    return max(FLAT_SPOT, round(out + robot.paw_radius + FLAT_MARGIN, 3))


@dataclass(frozen=True)
class Condition:
    """One physics condition: time step (s), floor friction, floor kind and height (m), the
    servos' (kp, kd) scales and their latency's change (frames)."""

    timestep: float
    friction: float
    floor: str = "flat"
    floor_height: float = 0.0
    gains: tuple[float, float] = (1.0, 1.0)
    latency: int = 0

    def variation(self, robot: Robot, base: Variation, seed: int) -> Variation:
        """`base` (a robot's own variation: strengths, mass, ...) under this condition, on the
        floor drawn from `seed`."""
        floor = None
        if self.floor != "flat":
            floor = Floor(
                self.floor,
                self.floor_height,
                seed,
                size=FLOOR_SIZE,
                cell=FLOOR_CELL,
                flat_radius=flat_spot(robot),
            )
        return dataclasses.replace(
            base,
            timestep=self.timestep,
            floor_friction=self.friction,
            floor=floor,
            gains=(base.gains[0] * self.gains[0], base.gains[1] * self.gains[1]),
            latency=max(0, base.latency_frames(robot) + self.latency),
        )

    def describe(self) -> str:
        floor = "flat" if self.floor == "flat" else f"{self.floor} {self.floor_height * 1e3:g} mm"
        servo = ""
        if self.gains != (1.0, 1.0) or self.latency:
            servo = f", kp×{self.gains[0]:g} kd×{self.gains[1]:g}, latency {self.latency:+d}"
        return f"{self.timestep * 1e3:g} ms, μ {self.friction:g}, {floor}{servo}"


FLOOR_SEED_STRIDE = 100_000
"""How far apart the floor seeds of a search's robots lie (`floor_seed`)."""


def floor_seed(seed: int, robot: int, conditions: int, condition: int) -> int:
    """The seed of the uneven floor that robot number `robot` of a set seeded `seed` walks in
    condition number `condition` (of `conditions`). Robot 0 walks the floors of `quadgait walk
    --robust --seed SEED`; each other robot of a search walks floors of its own, so that a
    search with `--robots 3` judges its trials on three floors of each kind. (With one floor
    set for all, a gait tuned on it walked 225 mm/s forward there and 191-223 on four other
    sets: docs/performance.md, issue 19.)"""
    return (seed + robot * FLOOR_SEED_STRIDE) * conditions + condition


ROBUST_CONDITIONS: tuple[Condition, ...] = (
    Condition(0.002, 0.9),
    Condition(0.001, 0.6, "ridges", 0.003, (0.7, 1.3), +1),
    Condition(0.002, 1.2, "mixed", 0.003, (1.3, 0.7), -1),
    Condition(0.001, 0.8, "ridges", 0.002, (1.3, 1.3), 0),
    Condition(0.002, 0.7, "bumps", 0.003, (0.7, 0.7), +1),
    Condition(0.001, 1.0, "mixed", 0.004, (1.0, 1.0), -1),
)
"""The conditions a figure must hold across to count (each run's floor from its seed)."""

VERIFY_CONDITIONS: tuple[Condition, ...] = (
    Condition(0.002, 0.65, "ridges", 0.004, (0.75, 1.25), +1),
    Condition(0.001, 1.1, "mixed", 0.003, (1.25, 0.75), -1),
    Condition(0.0005, 0.9, "bumps", 0.002, (1.0, 1.0), 0),
    Condition(0.002, 1.15, "ridges", 0.0025, (1.2, 1.2), +1),
)
"""The tuner's verification: conditions the search never sees."""
