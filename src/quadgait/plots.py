"""What does this gait look like? The paper's figures, drawn for any gait and robot.

* `timing`  — Fig. 3, the timing diagram: each leg's swing (raised) and stance over two periods.
* `stroke`  — Fig. 2, the stroke shapes: each leg's paw path seen from the side (x–z).
* `steps`   — Fig. 7, the maximum step of each leg: the region its landing point may reach,
  with the present command's stroke vectors.

With a command, the stroke figure also draws the paw path the motion engine really commands
where it departs from the designed one (the servo rate limit cuts corners at speed, above all
for gaits whose `step_limit` is `reach`), and the step figure draws it seen from above
(`commanded_stroke`).

Each returns a matplotlib `Figure` (no global pyplot state); `save` writes it atomically.
What the figures show is computed here once, apart from the drawing (`timing_rows`,
`stroke_paths`, `commanded_stroke`, `shown_vectors`, `scaled_strokes`, `step_outlines`,
`stroke_segments`, `body_outline` and the titles), so that the studio's browser figures
(`quadgait.studio.figures`) draw the same data.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from quadgait import gait as gait_module
from quadgait import kinematics
from quadgait import stroke as stroke_module
from quadgait.command import Command
from quadgait.engine import Engine
from quadgait.feasibility import StepLimits, command_gauge, step_limits
from quadgait.files import write_atomically
from quadgait.gait import Gait
from quadgait.gait_arrays import GaitArrays
from quadgait.posture import rotation_y
from quadgait.robots import LEG_NAMES, Robot
from quadgait.walk import stroke_map, stroke_vectors

# Longer than the ~400 lines a module should be: the figures' data (shared with the studio's
# browser figures) and their matplotlib drawings, kept together while the studio's figures are
# being split; the data part (down to `steps_title`) can become a module of its own.

LEG_LABELS = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}
LEG_COLOURS = {"fl": "#1f77b4", "fr": "#d62728", "rl": "#2ca02c", "rr": "#9467bd"}
BODY_COLOUR = "#dddddd"
FRONT_LEGS = ("fl", "fr")
"""The legs of the stroke figure's first panel; the others are drawn in the second."""
COMMANDED_LABEL = "commanded (rate-limited)"
COMMANDED_SHOWN_FROM = 0.001
"""m: the stroke figure draws a leg's commanded path where it departs this far from the design."""


# --- What the figures show (shared with quadgait.studio.figures) -------------------------------


def timing_rows(gait: Gait, periods: int = 2, samples: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 3 as step curves: times (periods·samples + 1,) from 0 to `periods`, in periods, and
    swing flags (4, same) for legs fl, fr, rl, rr, True while the paw is in the air.

    Each flag holds from its time to the next one; the last point closes the curve at `periods`.
    """
    _, in_air = gait_module.timing_diagram(gait, samples)
    index = np.arange(periods * samples + 1)
    return index / samples, in_air[:, index % samples]


@dataclass(frozen=True)
class StrokePath:
    """One leg's stroke in mm: x forward from its shoulder, y left and z up from the body centre.

    ``path`` (n, 3) is the paw over one period from touchdown; ``landing`` and ``leaving`` (3,)
    are where it touches down and lifts off.
    """

    path: np.ndarray
    landing: np.ndarray
    leaving: np.ndarray


def stroke_paths(
    gait: Gait, robot: Robot, vectors: np.ndarray, samples: int = 200
) -> dict[str, StrokePath]:
    """Fig. 2 as data: each leg's paw path (fl, fr, rl, rr) for stroke vectors (4, 2) m."""
    arrays = GaitArrays.of(robot, [gait])
    landing, leaving = arrays.stroke_ends(np.asarray(vectors, dtype=float)[None])
    origins = shoulder_origins(robot, arrays)
    paths = {}
    for index, name in enumerate(LEG_NAMES):
        _, paws = stroke_module.sample(
            gait.stroke,
            landing[0, index],
            leaving[0, index],
            arrays.lift[0, index],
            gait.power_ratio,
            samples,
        )
        origin = origins[index]
        paths[name] = StrokePath(
            path=(paws - origin) * 1000,
            landing=(landing[0, index] - origin) * 1000,
            leaving=(leaving[0, index] - origin) * 1000,
        )
    return paths


def shoulder_origins(robot: Robot, arrays: GaitArrays) -> np.ndarray:
    """(4, 3) m: where the stroke figure puts each leg's x = 0, in the level frame — its shoulder's
    x where the pitched body (first gait of `arrays`) holds it; y and z stay the level frame's."""
    rotation = rotation_y(arrays.posture.pitch[0])
    origins = np.zeros((4, 3))
    for index, name in enumerate(LEG_NAMES):
        origins[index, 0] = (rotation @ robot.legs[name].shoulder)[0]
    return origins


@dataclass(frozen=True)
class CommandedStroke:
    """The paw path the motion engine really commands, over one period of steady walking.

    The engine's servo limits move each joint target at most max_speed × frame from the last
    one: at speed this cuts the designed path's corners and reshapes the swing. Samples are the
    engine's motion frames in time order:

    ``phases`` (4, n): each leg's phase; ``stance`` (4, n): the leg is on the floor;
    ``targets`` (n, 12) rad: the joint targets sent (robot file's order);
    ``paws`` (4, n, 3) m: where those targets put each paw, level frame (forward kinematics);
    ``designed`` (4, n, 3) m: the stroke's paw targets at the same phases, before the limits;
    ``floor``: a paw centre's z on the floor, level frame, m.
    """

    phases: np.ndarray
    stance: np.ndarray
    targets: np.ndarray
    paws: np.ndarray
    designed: np.ndarray
    floor: float

    @property
    def departure(self) -> np.ndarray:
        """(4,) m: each leg's largest distance between the commanded and the designed paw."""
        return np.linalg.norm(self.paws - self.designed, axis=-1).max(axis=1)

    @property
    def stance_departure(self) -> np.ndarray:
        """(4,) m: the same over the stance samples only (0 for a leg with none)."""
        distance = np.linalg.norm(self.paws - self.designed, axis=-1)
        return np.where(self.stance, distance, 0.0).max(axis=1)

    @property
    def lift(self) -> np.ndarray:
        """(4,) m: how high each commanded paw rises above the floor."""
        return self.paws[..., 2].max(axis=1) - self.floor

    def path(self, leg: int) -> np.ndarray:
        """(n + 1, 3) m: leg `leg`'s commanded paw from touchdown round to it again (closed)."""
        order = np.argsort(self.phases[leg], kind="stable")
        return self.paws[leg, np.append(order, order[0])]


def commanded_stroke(
    robot: Robot,
    gait: Gait,
    command: Command | np.ndarray,
    periods: int = 3,
    limits: StepLimits | None = None,
) -> CommandedStroke:
    """Run the motion engine on `command` (vx, vy, wz) for `periods` gait periods from a
    standstill; the last period's joint targets, with their paw positions and the designed ones.
    `limits`: the gait's step limits if the caller has them (else computed, tens of ms).

    The first periods let the rate-limited targets settle into their steady cycle. A period
    that is not a whole number of frames is sampled over the nearest whole number.
    """
    if periods < 1:
        raise ValueError(f"periods must be at least 1, got {periods!r}")
    vector = command.as_array() if isinstance(command, Command) else np.asarray(command)
    engine = Engine(robot, gait, limits=limits)
    count = max(1, round(gait.period / engine.frame))
    targets = np.empty((count, 12))
    designed = np.empty((count, 4, 3))
    clock = np.empty(count)
    stance = np.empty((count, 4), dtype=bool)
    first = (periods - 1) * count
    for index in range(periods * count):
        frame_targets = engine.step(vector)
        if index >= first:
            targets[index - first] = frame_targets
            designed[index - first] = engine.paws
            clock[index - first] = engine.clock
            stance[index - first] = engine.stance
    phases = (clock[None, :] + gait.leg_phase_offsets[:, None]) % 1.0  # (4, n)
    posture = GaitArrays.of(robot, [engine.gait]).posture
    angles = targets.reshape(count, 4, 3)
    in_leg = np.stack(
        [
            kinematics.forward(robot.legs[name], angles[:, index])
            for index, name in enumerate(LEG_NAMES)
        ],
        axis=1,
    )  # (n, 4, 3)
    level = posture.level_frame(in_leg[None])[0]
    return CommandedStroke(
        phases=phases,
        stance=stance.T,
        targets=targets,
        paws=np.swapaxes(level, 0, 1),
        designed=np.swapaxes(designed, 0, 1),
        floor=float(posture.floor[0]),
    )


def scaled_strokes(
    arrays: GaitArrays, limits: StepLimits, command: np.ndarray
) -> tuple[np.ndarray, float]:
    """The command's (vx, vy, wz) stroke vectors (4, 2) m for the first gait of `arrays`,
    scaled as a whole within the step limits as the motion engine scales it
    (`feasibility.command_gauge`), and the scale factor in [0, 1]."""
    command = np.asarray(command, dtype=float)[None]
    vectors = stroke_vectors(command, arrays.centres[:1], arrays.stance_time[:1])
    limits = StepLimits(
        limits.directions,
        limits.length[:1],
        None if limits.reach is None else limits.reach[:1],
    )
    to_stroke = stroke_map(arrays.centres[:1], arrays.stance_time[:1])
    gauge = float(command_gauge(to_stroke, [arrays.gaits[0].turn_scale], limits, command)[0])
    scale = 1.0 / max(gauge, 1.0)
    return vectors[0] * scale, scale


def shown_vectors(
    robot: Robot,
    arrays: GaitArrays,
    command: np.ndarray | None = None,
    limits: StepLimits | None = None,
) -> np.ndarray:
    """The stroke vectors (4, 2) m the stroke figure shows for the first gait of `arrays`.

    The command's, scaled within the step limits; with no command, a forward stroke of half each
    leg's forward step limit. `limits` are computed (tens of ms) when not given.
    """
    if limits is None:
        limits = step_limits(robot, arrays)
    if command is not None:
        return scaled_strokes(arrays, limits, command)[0]
    vectors = np.zeros((4, 2))
    vectors[:, 0] = 0.5 * limits.length[0, :, 0]  # direction 0 is straight ahead
    return vectors


def step_outlines(arrays: GaitArrays, limits: StepLimits) -> np.ndarray:
    """Fig. 7 as data: each leg's landing-point reach, (4, K + 1, 2) mm (x forward, y left).

    For each of the K directions of the limits, the landing point of the longest stroke: half
    of it ahead of the leg's stroke centre. Each outline is closed (its last point is its first).
    The first gait of `arrays` only.
    """
    unit = np.stack((np.cos(limits.directions), np.sin(limits.directions)), axis=-1)
    outline = arrays.centres[0][:, None, :] + 0.5 * limits.length[0, :, :, None] * unit
    return np.concatenate((outline, outline[:, :1]), axis=1) * 1000


def stroke_segments(arrays: GaitArrays, vectors: np.ndarray) -> np.ndarray:
    """Each leg's stroke seen from above, (4, 2, 2) mm: from leaving to landing, (x, y) each.

    The arrow of travel for stroke vectors (4, 2) m of the first gait of `arrays`.
    """
    landing, leaving = arrays.stroke_ends(np.asarray(vectors, dtype=float)[None])
    return np.stack((leaving[0, :, :2], landing[0, :, :2]), axis=1) * 1000


def body_outline(robot: Robot) -> np.ndarray:
    """The torso seen from above, a closed outline (5, 2) in mm (x forward, y left)."""
    length, width = (size * 500 for size in robot.body.size[:2])
    return np.array(
        [[length, width], [-length, width], [-length, -width], [length, -width], [length, width]]
    )


def timing_title(gait: Gait) -> str:
    """The timing figure's title: the gait's name, β, α, φ and period (to 3 figures: a tuned
    gait's 0.18029 s reads as 0.18 s)."""
    return (
        f"{gait.name}: β = {gait.power_ratio:.3g}, α = {gait.left_right_phase:.3g}, "
        f"φ = {gait.diagonal_phase:.3g}, period {gait.period:.3g} s"
    )


def stroke_title(gait: Gait) -> str:
    """The stroke figure's title: the gait's name, stroke shape and β."""
    return f"{gait.name}: {gait.stroke} stroke, β = {gait.power_ratio:.3g}"


def steps_title(gait: Gait, scale: float | None = None) -> str:
    """The step figure's title, with the command's scale factor when a command is shown."""
    if scale is None:
        return f"{gait.name}: maximum step of each leg (landing-point reach)"
    return f"{gait.name}: max step per leg; command scaled ×{scale:.2f}"


# --- The matplotlib figures --------------------------------------------------------------------


def timing(gait: Gait, periods: int = 2, marker: float | None = None) -> Figure:
    """The paper's Fig. 3 for this gait: zero on the floor, raised while in the air.

    `marker` (a clock phase in [0, 1)) draws the present moment.
    """
    time, swing = timing_rows(gait, periods)
    figure = Figure(figsize=(7, 3.2), layout="constrained")
    axes = figure.add_subplot()
    for row, name in enumerate(LEG_NAMES):
        level = 3 - row
        axes.fill_between(
            time, level, level + 0.6 * swing[row], step="post", color=LEG_COLOURS[name]
        )
        axes.plot(time, level + 0.6 * swing[row], drawstyle="steps-post", color="black", lw=0.8)
    if marker is not None:
        for k in range(periods):
            axes.axvline(marker + k, color="orange", lw=1.5)
    axes.set_yticks([3, 2, 1, 0], [LEG_LABELS[name] for name in LEG_NAMES])
    axes.set_xlabel("time (periods)")
    axes.set_xlim(0, periods)
    axes.set_title(f"{timing_title(gait)}  (raised: paw in the air)")
    return figure


def stroke(gait: Gait, robot: Robot, command: Command | None = None) -> Figure:
    """The paper's Fig. 2 for this gait: each leg's paw path from the side, shoulder at 0.

    With no command, each leg takes a forward stroke of half its forward step limit. With one,
    a leg whose commanded path (`commanded_stroke`) departs from the designed one by more than
    `COMMANDED_SHOWN_FROM` has it drawn dashed beside it.
    """
    arrays = GaitArrays.of(robot, [gait])
    vectors = shown_vectors(robot, arrays, None if command is None else command.as_array())
    commanded = None if command is None else commanded_stroke(robot, gait, command)
    figure = Figure(figsize=(8, 3.6), layout="constrained")
    panels = figure.subplots(1, 2, sharey=True)
    origins = shoulder_origins(robot, arrays)
    labelled = set()
    for index, (name, stroke_path) in enumerate(stroke_paths(gait, robot, vectors).items()):
        axes = panels[0 if name in FRONT_LEGS else 1]
        path = stroke_path.path
        axes.plot(path[:, 0], path[:, 2], color=LEG_COLOURS[name], label=LEG_LABELS[name])
        for point, mark in ((stroke_path.landing, "v"), (stroke_path.leaving, "^")):
            axes.plot(
                point[0], point[2], mark, color=LEG_COLOURS[name], ms=9, mec="black", zorder=3
            )
        if commanded is not None and commanded.departure[index] > COMMANDED_SHOWN_FROM:
            drawn = (commanded.path(index) - origins[index]) * 1000
            (line,) = axes.plot(
                drawn[:, 0],
                drawn[:, 2],
                "--",
                color=LEG_COLOURS[name],
                label="_" if axes in labelled else COMMANDED_LABEL,
            )
            line.set_gid(f"commanded {name}")
            labelled.add(axes)
    figure.suptitle(f"{stroke_title(gait)} (▼ landing, ▲ leaving)")
    for axes, title in zip(panels, ("front legs", "rear legs"), strict=True):
        axes.set_title(title)
        axes.margins(0.15)
        axes.set_xlabel("x forward from the shoulder (mm)")
        axes.set_aspect("equal", adjustable="datalim")
        axes.grid(alpha=0.3)
        axes.legend(fontsize=8, loc="upper right")
    panels[0].set_ylabel("z above the body centre (mm)")
    _fit_strokes(figure, panels)
    return figure


def _fit_strokes(figure: Figure, panels) -> None:
    """Widen the shared z range until each panel's whole stroke fits at equal scale.

    On shared axes matplotlib meets an equal aspect by changing each panel's x limits, which
    would cut off a stroke much longer than it is high; given enough z it only widens them.
    """
    figure.draw_without_rendering()  # lays the panels out: their shapes are known
    width, height = figure.get_size_inches()
    low, high = panels[0].get_ylim()
    needed = high - low
    for axes in panels:
        box = axes.get_position()
        x_low, x_high = axes.dataLim.intervalx
        shape = (box.height * height) / (box.width * width)
        needed = max(needed, 1.35 * (x_high - x_low) * shape)  # margins, as axes.margins(0.15)
    middle = 0.5 * (low + high)
    panels[0].set_ylim(middle - 0.5 * needed, middle + 0.5 * needed)


def steps(gait: Gait, robot: Robot, command: Command | None = None) -> Figure:
    """The paper's Fig. 7 for this gait: each leg's maximum step, seen from above.

    For every direction of travel the curve marks the farthest landing point (half the maximum
    stroke from the stroke centre); arrows show the command's stroke vectors if one is given,
    and dashed lines the paws' commanded paths seen from above (`commanded_stroke`).
    """
    arrays = GaitArrays.of(robot, [gait])
    limits = step_limits(robot, arrays, directions=72)
    figure = Figure(figsize=(5.5, 6), layout="constrained")
    axes = figure.add_subplot()
    body = body_outline(robot)
    axes.add_patch(Polygon(body[:, ::-1], closed=True, facecolor=BODY_COLOUR, ec="grey"))
    centres = arrays.centres[0] * 1000
    for name, outline, centre in zip(
        LEG_NAMES, step_outlines(arrays, limits), centres, strict=True
    ):
        axes.plot(outline[:, 1], outline[:, 0], color=LEG_COLOURS[name], label=LEG_LABELS[name])
        axes.plot(centre[1], centre[0], "+", color="black")
    scale = None
    if command is not None:
        vectors, scale = scaled_strokes(arrays, limits, command.as_array())
        for start, end in stroke_segments(arrays, vectors):
            axes.annotate(
                "",
                xy=(end[1], end[0]),
                xytext=(start[1], start[0]),
                arrowprops={"arrowstyle": "->", "color": "black"},
            )
        commanded = commanded_stroke(robot, gait, command)
        for index, name in enumerate(LEG_NAMES):
            path = commanded.path(index) * 1000
            (line,) = axes.plot(
                path[:, 1],
                path[:, 0],
                "--",
                color=LEG_COLOURS[name],
                lw=1,
                label=COMMANDED_LABEL if index == 0 else "_",
            )
            line.set_gid(f"commanded {name}")
    axes.set_title(steps_title(gait, scale))
    axes.invert_xaxis()  # y left is drawn to the left, as seen from above with x up
    axes.set_xlabel("y left (mm)")
    axes.set_ylabel("x forward (mm)")
    axes.set_aspect("equal")
    axes.grid(alpha=0.3)
    axes.legend(fontsize=8, loc="center")
    return figure


def save(figure: Figure, path: str | os.PathLike[str]) -> None:
    """Write a figure (format from the suffix: .png, .svg, .pdf) atomically."""
    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=120)
    write_atomically(path, buffer.getvalue())
