"""What is the robot walking on? Flat floors and uneven ones as MuJoCo height fields.

A `Floor` names a kind, a height and a seed; `add_floor` puts it into a model's `MjSpec`:

- ``flat``: MuJoCo's plane, as every run had before uneven floors.
- ``bumps``: smooth random bumps of ±`height`, 20–60 mm across, one in each 64 mm square of a
  lattice (raised cosines, so the floor stays smooth where a paw rolls over it).
- ``ridges``: ridges `height` high and 10 mm wide — carpet seams, field lines, cables — in two
  families of parallel ridges, one across the x axis (met walking forward and backward), one
  across the y axis (met walking sideways), each family turned by up to 30° from square to its
  axis and each ridge 60–140 mm from the last (100 mm on average); and steps, rectangles of
  carpet 0.15–0.6 m a side at random angles raised by `height` (about one a square metre), the
  ridges running over them.
- ``mixed``: the ridges and steps, over the bumps at half their height.

Issue 19 measured these by replaying recorded targets on height fields: bumps alone changed no
gait's speed, dragging or not; ridges 2–4 mm high every 100 mm took a trot that drags its paws
from 187 to 82–170 mm/s. Edges, not smooth bumps, judge whether a gait lifts its paws; so ridges
and steps raise whole grid points, and their sides rise over one cell, as steep as the grid
allows.

Each uneven floor is one height field over a square patch, `size` a side (6.8 m by default),
laid `tiles` × `tiles` times side by side centred on the origin: copies of one field (one asset,
one geom a copy), so that a fast robot has floor to the end of its run at no cost in memory.
The field falls to height 0 over `BLEND` at the patch's border, so that copies meet without a
seam. `Floor.covering` gives the tiles a run needs (`quadgait.sim.run.walk_batch` asks it from
each run's command and time): issue 19 measured the Go1 falling at x = 3.04 m, the edge of a
single 6 m patch, in every uneven condition at 0.95 m/s. Beyond the last copy there is nothing:
a robot walking past it falls, and the measurement counts the fall.

The grid's `cell` is 2.5 mm by default, so that a 10 mm ridge is 4 points across and an edge
meets a paw as a sharp one would: a 14 mm paw pushes against the top corner of a 2 mm edge
along a normal 31° from the vertical (38° for 3 mm); the edge's face, rising over one cell,
leans 39° (50° for 3 mm), more, so the paw touches the corner, not the face. That is 2721²
points, 30 MB of float32 in each model. A coarser grid (down to `CELL_LIMITS`) is cheaper but
its edges are ramps that a paw pushes up: at 4 mm a 2 mm edge's face leans 27°, a 3 mm one's
37°. Robots on flat and uneven floors step together in one `mujoco.batch.Batch`, whose models
must give MjData one layout: so each floor holds as many geoms as the batch's most tiled one
(`add_floor`'s `geoms`, the rest placeholders that collide with nothing).

The field is exactly flat, at height 0, within `flat_radius` of the origin, and rises to its
full height over the next `BLEND`, so that a robot stands up at the origin on a flat spot.
Heights are metres above z = 0, `heights(floor)[row, col]` at x = -size/2 + col·spacing,
y = -size/2 + row·spacing (MuJoCo's order: rows along y). `floor_height` is the surface MuJoCo
collides with: linear on the two triangles of each grid cell, split along the diagonal from
(col, row) to (col + 1, row + 1) (`mjc_ConvexHField`).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

KINDS = ("flat", "bumps", "ridges", "mixed")
"""The kinds of floor."""

BOUNDS: dict[str, tuple[float, float, str]] = {
    "height": (0.0, 0.02, "m"),
    "size": (0.5, 12.0, "m"),
    "cell": (0.001, 0.02, "m"),
    "flat_radius": (0.0, 1.0, "m"),
}
"""Each number's allowed range (inclusive) and unit."""

MAX_TILES = 25
"""The most copies of the patch along a side (625 geoms: 75 m of floor at the default size)."""

MAX_POINTS = 4097 * 4097
"""The most grid points a height field may have (64 MiB of float32 in the model)."""

BLEND = 0.1
"""Distance over which the field rises from the flat spot at the origin to its full height, m."""

BASE = 0.05
"""Depth of the height field's solid below its lowest point, m (MuJoCo's base_z)."""

BUMP_LATTICE = 0.064
"""Side of the lattice squares holding one bump each, m (the widest bump, 60 mm, fits)."""
BUMP_ACROSS = (0.020, 0.060)
"""Range of a bump's width, m."""
RIDGE_WIDTH = 0.010
"""A ridge's width at half its height, m (on average: a whole number of grid points)."""
RIDGE_GAP = (0.060, 0.140)
"""Range of the distance from one ridge to the next in a family, m (100 mm on average)."""
RIDGE_TURN = math.radians(30.0)
"""A family of ridges is turned by up to this angle from square to its axis, rad."""
STEP_SIDE = (0.15, 0.60)
"""Range of a step's sides, m."""
STEP_DENSITY = 1.0
"""Steps per square metre of floor."""

RGBA = (0.8, 0.8, 0.75, 1.0)
"""The floor's colour."""

CELL_LIMITS = {
    "bumps": (BUMP_ACROSS[0] / 4, "the narrowest bump 4 points across"),
    "ridges": (RIDGE_WIDTH / 2, "a ridge at least 2 points across on every row"),
    "mixed": (RIDGE_WIDTH / 2, "a ridge at least 2 points across on every row"),
}
"""The coarsest grid that still draws each kind, m, and why (edges are gentler ramps on it:
module docstring)."""


class FloorError(ValueError):
    """A floor's setting is unknown or outside its allowed range; `field` names it."""

    def __init__(self, message: str, field: str) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Floor:
    """What a robot walks on.

    ``kind``: one of `KINDS`. ``height``: the bumps' amplitude, and the ridges' and steps'
    height (m; the flat floor ignores it). ``seed``: a new field for each (the same field for
    the same seed). ``size``: the side of the square patch centred on the origin (m).
    ``cell``: the grid's spacing (m; the spacing used is ``size`` divided by a whole number of
    cells, at most ``cell``). ``flat_radius``: the radius of the flat spot at the origin (m).
    ``tiles``: copies of the patch along each side, an odd number (the centre one at the
    origin; `covering`).
    """

    kind: str = "flat"
    height: float = 0.003
    seed: int = 0
    size: float = 6.8
    cell: float = 0.0025
    flat_radius: float = 0.15
    tiles: int = 1

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise FloorError(f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}", "kind")
        for name, (low, high, unit) in BOUNDS.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise FloorError(f"{name} must be a number, got {value!r}", name)
            if not low <= value <= high:
                raise FloorError(
                    f"{name} must be within {low:g}…{high:g} {unit}, got {value!r}", name
                )
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise FloorError(f"seed must be a whole number ≥ 0, got {self.seed!r}", "seed")
        tiles = self.tiles
        if (
            isinstance(tiles, bool)
            or not isinstance(tiles, numbers.Integral)
            or not 1 <= tiles <= MAX_TILES
            or tiles % 2 == 0
        ):
            raise FloorError(
                f"tiles must be an odd whole number within 1…{MAX_TILES}, got {self.tiles!r}",
                "tiles",
            )
        limit, reason = CELL_LIMITS.get(self.kind, (math.inf, ""))
        if self.cell > limit:
            raise FloorError(
                f"cell must be at most {limit * 1000:.3g} mm for {self.kind} ({reason}), "
                f"got {self.cell!r}",
                "cell",
            )
        if self.points**2 > MAX_POINTS:
            raise FloorError(
                f"cell {self.cell:g} m over size {self.size:g} m makes {self.points}² grid "
                f"points, more than {MAX_POINTS} (make cell larger or size smaller)",
                "cell",
            )

    @property
    def points(self) -> int:
        """Grid points along each side."""
        return math.ceil(self.size / self.cell - 1e-9) + 1

    @property
    def spacing(self) -> float:
        """The grid's spacing, m."""
        return self.size / (self.points - 1)

    @property
    def reach(self) -> float:
        """How far from the origin the floor reaches in every direction, m."""
        return math.inf if self.kind == "flat" else self.tiles * self.size / 2

    @property
    def geoms(self) -> int:
        """The geoms it puts in a model: one, or one a copy of the patch."""
        return 1 if self.kind == "flat" else self.tiles**2

    def covering(self, distance: float) -> Floor:
        """This floor with tiles enough that a robot going `distance` m from the origin, in
        any direction, still has `MARGIN` of floor ahead (the copies' count capped at
        `MAX_TILES`)."""
        if self.kind == "flat":
            return self
        needed = max(0.0, float(distance) + MARGIN - self.size / 2)
        tiles = min(MAX_TILES, 1 + 2 * math.ceil(needed / self.size - 1e-9))
        return dataclasses.replace(self, tiles=max(self.tiles, tiles))


PLACEHOLDER_AFFINITY = 1 << 30
"""The contact bit of the floor's placeholder geoms: no geom of a quadgait model has it."""

MARGIN = 0.5
"""Floor a robot keeps ahead of it at the end of its run, m (`Floor.covering`): a body's
length and a stride."""


@lru_cache(maxsize=4)
def heights(floor: Floor) -> np.ndarray:
    """The floor's heights (points, points), m above z = 0, rows along y (module docstring).

    Read-only float32; zeros for the flat floor. The last few floors asked for are kept, so
    that robots on one floor share one computation (and `floor_height` costs a lookup).
    """
    n = floor.points
    field = np.zeros((n, n), dtype=np.float32)
    if floor.kind != "flat":
        axis = (np.arange(n) * floor.spacing - floor.size / 2).astype(np.float32)
        # One stream per part, so that ``mixed`` is the other two with the same seed.
        bumps, ridges, steps = (np.random.default_rng([floor.seed, part]) for part in range(3))
        if floor.kind in ("bumps", "mixed"):
            amplitude = floor.height if floor.kind == "bumps" else floor.height / 2
            _add_bumps(field, axis, amplitude, bumps)
        if floor.kind in ("ridges", "mixed"):
            raised = _steps(axis, steps).astype(np.float32) + _ridges(axis, ridges)
            field += np.float32(floor.height) * raised  # a ridge on a step: two high
        _flatten_origin(field, axis, floor.flat_radius)
        _flatten_border(field, axis)
    field.flags.writeable = False
    return field


def _add_bumps(
    field: np.ndarray, axis: np.ndarray, amplitude: float, rng: np.random.Generator
) -> None:
    """One bump in each `BUMP_LATTICE` square: a·cos²(π u / d)·cos²(π v / d) for |u|, |v| <
    d / 2 about its centre, d within `BUMP_ACROSS`, the centre placed so that the bump stays
    inside its square (bumps never overlap: the floor stays within ±amplitude),
    a = ±amplitude·U(0.5, 1). Separable, so each lattice row costs one product."""
    start = float(axis[0])
    count = math.ceil((float(axis[-1]) - start) / BUMP_LATTICE) + 1
    across = rng.uniform(*BUMP_ACROSS, (count, count))
    corner = np.arange(count) * BUMP_LATTICE + start
    free = BUMP_LATTICE - across
    centre_x = corner[None, :] + across / 2 + rng.uniform(0, 1, (count, count)) * free
    centre_y = corner[:, None] + across / 2 + rng.uniform(0, 1, (count, count)) * free
    peak = rng.choice([-1.0, 1.0], (count, count)) * rng.uniform(0.5, 1.0, (count, count))
    square = ((axis - start) // BUMP_LATTICE).astype(np.intp)  # each point's lattice index
    for row in range(count):
        rows = np.flatnonzero(square == row)
        if rows.size == 0:
            continue
        d = across[row, square]  # along x: each column's bump in this lattice row
        along = _raised_cosine((axis - centre_x[row, square]) / d)
        along *= (amplitude * peak[row, square]).astype(np.float32)
        v = (axis[rows, None] - centre_y[row, None, :]) / across[row, None, :]
        field[rows] += _raised_cosine(v)[:, square] * along


def _raised_cosine(t: np.ndarray) -> np.ndarray:
    """cos²(π t) within |t| < 1/2, 0 beyond: a smooth bump 1 wide."""
    return np.where(np.abs(t) < 0.5, np.cos(np.pi * t) ** 2, 0.0).astype(np.float32)


def _ridges(axis: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Where the ridges are (points, points): two families, one across the x axis (running
    along y), one across the y axis; where ridges cross, one ridge."""
    on = np.zeros((axis.size, axis.size), dtype=bool)
    _ridge_family(on, axis, rng)  # across x: each row meets each ridge once
    _ridge_family(on.T, axis, rng)  # across y: the same, columns for rows
    return on


def _ridge_family(on: np.ndarray, axis: np.ndarray, rng: np.random.Generator) -> None:
    """Mark parallel ridges x·cos θ + y·sin θ = c in `on` (rows along y, columns along x), θ
    within ±`RIDGE_TURN`, c from a walk of `RIDGE_GAP` steps wide enough to reach the corners
    (parallel, so that the spacing holds everywhere on the patch).

    A ridge is the grid points within `RIDGE_WIDTH` / 2 of its line (4 or 5 across on a
    2.5 mm grid): `RIDGE_WIDTH` wide at half height on average (along a row, over the turn's
    cosine).
    """
    spacing = float(axis[1] - axis[0])
    half = float(-axis[0])
    reach = half * (1 + math.tan(RIDGE_TURN))  # lines this far out still cross the patch
    offsets = []
    position = -reach - rng.uniform(0, RIDGE_GAP[1])
    while position < reach:
        position += rng.uniform(*RIDGE_GAP)
        offsets.append(position)
    turn = rng.uniform(-RIDGE_TURN, RIDGE_TURN)
    cosine, sine = math.cos(turn), math.sin(turn)
    # On each row a ridge covers |column − its line's column| ≤ w / (2 s cos θ).
    reach_cells = RIDGE_WIDTH / (2 * spacing * cosine)
    window = np.arange(-math.ceil(reach_cells) - 1, math.ceil(reach_cells) + 2)
    # Each line's column on each row (fractional), (ridge, row, 1): x = (c − y·sin θ) / cos θ.
    offset = np.asarray(offsets)[:, None, None]
    middle = ((offset - axis[None, :, None] * sine) / cosine + half) / spacing
    cols = np.rint(middle).astype(np.intp) + window
    near = (np.abs(cols - middle) <= reach_cells) & (cols >= 0) & (cols < axis.size)
    rows = np.broadcast_to(np.arange(axis.size)[None, :, None], cols.shape)
    on[rows[near], cols[near]] = True


def _steps(axis: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Where the steps are (points, points): rectangles at random places and angles
    (`STEP_DENSITY` a square metre, sides within `STEP_SIDE`), the grid points inside them;
    where they overlap, one step."""
    on = np.zeros((axis.size, axis.size), dtype=bool)
    start, end = float(axis[0]), float(axis[-1])
    count = rng.poisson(STEP_DENSITY * (end - start) ** 2)
    centres = rng.uniform(start, end, (count, 2))
    sides = rng.uniform(*STEP_SIDE, (count, 2))
    turns = rng.uniform(0, np.pi, count)
    for (x, y), (length, width), turn in zip(centres, sides, turns, strict=True):
        reach = math.hypot(length, width) / 2
        c0, c1 = np.searchsorted(axis, [x - reach, x + reach])
        r0, r1 = np.searchsorted(axis, [y - reach, y + reach])
        dx, dy = axis[c0:c1] - x, axis[r0:r1] - y
        cosine, sine = math.cos(turn), math.sin(turn)
        along = np.abs((dx * cosine)[None, :] + (dy * sine)[:, None])
        across = np.abs((dy * cosine)[:, None] - (dx * sine)[None, :])
        on[r0:r1, c0:c1] |= (along <= length / 2) & (across <= width / 2)
    return on


def _flatten_origin(field: np.ndarray, axis: np.ndarray, flat_radius: float) -> None:
    """Scale the field by 0 within `flat_radius` of the origin (and a cell's diagonal more, so
    that every triangle reaching into it is flat), 1 from `BLEND` further, a smoothstep
    between."""
    start = flat_radius + math.sqrt(2) * float(axis[1] - axis[0])
    c0, c1 = np.searchsorted(axis, [-start - BLEND, start + BLEND])
    part = axis[c0:c1]
    radius = np.hypot(part[None, :], part[:, None])
    field[c0:c1, c0:c1] *= _smoothstep((radius - start) / BLEND)


def _flatten_border(field: np.ndarray, axis: np.ndarray) -> None:
    """Scale the field to 0 at the patch's border (and within a cell of it), 1 from `BLEND`
    further in, a smoothstep between: copies laid side by side meet at height 0."""
    spacing = float(axis[1] - axis[0])
    inside = float(axis[-1]) - np.abs(axis.astype(float))  # distance to the nearer border
    ramp = _smoothstep((inside - spacing) / BLEND).astype(np.float32)
    field *= ramp[None, :]
    field *= ramp[:, None]


def _smoothstep(t: np.ndarray) -> np.ndarray:
    """0 below t = 0, 1 above t = 1, 3t² − 2t³ between."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3 - 2 * t)


def _into_centre(v: np.ndarray, size: float) -> np.ndarray:
    """A coordinate beyond the centre copy taken into it (the copies repeat every `size`)."""
    return np.where(np.abs(v) > size / 2, (v + size / 2) % size - size / 2, v)


def floor_height(floor: Floor, x, y) -> np.ndarray:
    """The floor's height at (x, y) (m; arrays broadcast), as MuJoCo collides with it: linear
    on each grid cell's two triangles. NaN beyond the last copy's edge (there is no floor)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    if floor.kind == "flat":
        return np.zeros(x.shape)
    beyond = (np.abs(x) > floor.reach) | (np.abs(y) > floor.reach)
    x, y = _into_centre(x, floor.size), _into_centre(y, floor.size)
    field = heights(floor)
    n, spacing = floor.points, floor.spacing
    u = (x + floor.size / 2) / spacing
    v = (y + floor.size / 2) / spacing
    outside = ~((u >= 0) & (u <= n - 1) & (v >= 0) & (v <= n - 1))
    col = np.clip(np.floor(u), 0, n - 2).astype(np.intp)
    row = np.clip(np.floor(v), 0, n - 2).astype(np.intp)
    u, v = np.clip(u - col, 0, 1), np.clip(v - row, 0, 1)
    z00, z10 = field[row, col], field[row, col + 1]
    z01, z11 = field[row + 1, col], field[row + 1, col + 1]
    upper = z00 + u * (z11 - z01) + v * (z01 - z00)  # v ≥ u: (0,0) (0,1) (1,1)
    lower = z00 + u * (z10 - z00) + v * (z11 - z10)  # u > v: (0,0) (1,0) (1,1)
    return np.where(outside | beyond, np.nan, np.where(v >= u, upper, lower))


def _file_name(floor: Floor) -> str:
    """The height field's file among the spec's assets: named by the floor's settings."""
    return (
        f"floor-{floor.kind}-{floor.height * 1000:g}mm-seed{floor.seed}-{floor.size:g}m-"
        f"{floor.cell * 1000:g}mm-flat{floor.flat_radius:g}m.bin"
    )


def add_floor(
    spec: mujoco.MjSpec,
    floor: Floor,
    friction: float,
    softness: float | None = None,
    geoms: int | None = None,
) -> None:
    """Add the floor to a model: a geom named ``floor`` (a plane, or a height field and its
    asset, also ``floor``; its other copies ``floor_ROW_COL``), with priority in contacts so
    that its `friction` is the paws' (sliding; torsional and rolling small), three contact
    dimensions, and `softness` as the contact's time constant (s, MuJoCo's solref) where
    given. `geoms`: the floor geoms the model must hold (at least `Floor.geoms`; the rest
    touch nothing), so that robots on floors of different tiles step in one batch, whose
    models must give MjData one layout."""
    geoms = floor.geoms if geoms is None else geoms
    if geoms < floor.geoms:
        raise ValueError(f"geoms must be at least the floor's {floor.geoms}, got {geoms!r}")
    if not friction > 0:
        raise ValueError(f"friction must be positive, got {friction!r}")
    if softness is not None and not softness > 0:
        raise ValueError(f"softness must be positive, got {softness!r}")
    if floor.kind == "flat":
        geom = spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05]
        )
    else:
        field = heights(floor)
        low, high = float(field.min()), float(field.max())
        rise = max(high - low, 1e-6)  # MuJoCo scales the field's [0, 1] to this
        # Through the spec's assets as MuJoCo's binary hfield file (int32 nrow, ncol, then
        # float32 data): copied in one piece, where `userdata` converts point by point.
        file = _file_name(floor)
        header = np.array([floor.points, floor.points], dtype=np.int32).tobytes()
        data = ((field - low) / np.float32(rise)).astype(np.float32).tobytes()
        spec.assets = {**spec.assets, file: header + data}
        spec.add_hfield(name="floor", file=file, size=[floor.size / 2, floor.size / 2, rise, BASE])
        # The field's lowest point: height 0 is z = 0 (the borders, where copies meet, are 0).
        offsets = (np.arange(floor.tiles) - floor.tiles // 2) * floor.size
        for row, y in enumerate(offsets):
            for col, x in enumerate(offsets):
                centre = x == 0 and y == 0
                _floor_geom(
                    spec.worldbody.add_geom(
                        name="floor" if centre else f"floor_{row}_{col}",
                        type=mujoco.mjtGeom.mjGEOM_HFIELD,
                        hfieldname="floor",
                        pos=[float(x), float(y), low],
                    ),
                    friction,
                    softness,
                )
    if floor.kind == "flat":
        _floor_geom(geom, friction, softness)
    for index in range(geoms - floor.geoms):  # placeholders: no contacts, never drawn
        spec.worldbody.add_geom(
            name=f"floor_unused_{index}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[0.001, 0, 0],
            pos=[0, 0, -1],
            # A bit of affinity that no geom's type has: in the bounding-volume tree like the
            # copies (its size is part of MjData's layout), yet colliding with nothing.
            contype=0,
            conaffinity=PLACEHOLDER_AFFINITY,
            group=5,
            rgba=[0, 0, 0, 0],
        )


def _floor_geom(geom: mujoco.MjsGeom, friction: float, softness: float | None) -> None:
    geom.friction = [friction, 0.005, 0.0001]
    geom.priority = 1
    geom.condim = 3
    geom.rgba = list(RGBA)
    if softness is not None:
        geom.solref = [softness, 1.0]
