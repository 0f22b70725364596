"""What does this gait look like? The paper's figures, drawn for any gait and robot.

* `timing`  — Fig. 3, the timing diagram: each leg's swing (raised) and stance over two periods.
* `stroke`  — Fig. 2, the stroke shapes: each leg's paw path seen from the side (x–z).
* `steps`   — Fig. 7, the maximum step of each leg: the region its landing point may reach,
  with the present command's stroke vectors.

Each returns a matplotlib `Figure` (no global pyplot state); `save` writes it atomically.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from quadgait import gait as gait_module
from quadgait import stroke as stroke_module
from quadgait import walk
from quadgait.files import write_atomically
from quadgait.gait import Gait
from quadgait.robots import LEG_NAMES, Robot

LEG_LABELS = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}
LEG_COLOURS = {"fl": "#1f77b4", "fr": "#d62728", "rl": "#2ca02c", "rr": "#9467bd"}


def timing(gait: Gait, periods: int = 2, marker: float | None = None) -> Figure:
    """The paper's Fig. 3 for this gait: zero on the floor, raised while in the air.

    `marker` (a clock phase in [0, 1)) draws the present moment.
    """
    samples = 400
    clock, in_air = gait_module.timing_diagram(gait, samples)
    figure = Figure(figsize=(7, 3.2), layout="constrained")
    axes = figure.add_subplot()
    time = np.concatenate([clock + k for k in range(periods)])
    for row, name in enumerate(LEG_NAMES):
        level = 3 - row
        swing = np.tile(in_air[row], periods)
        axes.fill_between(time, level, level + 0.6 * swing, step="post", color=LEG_COLOURS[name])
        axes.plot(time, level + 0.6 * swing, drawstyle="steps-post", color="black", lw=0.8)
    if marker is not None:
        for k in range(periods):
            axes.axvline(marker + k, color="orange", lw=1.5)
    axes.set_yticks([3, 2, 1, 0], [LEG_LABELS[name] for name in LEG_NAMES])
    axes.set_xlabel("time (periods)")
    axes.set_xlim(0, periods)
    axes.set_title(
        f"{gait.name}: β = {gait.power_ratio:g}, α = {gait.left_right_phase:g}, "
        f"φ = {gait.diagonal_phase:g}, period {gait.period:g} s  (raised: paw in the air)"
    )
    return figure


def stroke(gait: Gait, robot: Robot, command: walk.Command | None = None) -> Figure:
    """The paper's Fig. 2 for this gait: each leg's paw path from the side, shoulder at 0.

    With no command, each leg takes a forward stroke of half its forward step limit.
    """
    arrays = walk.GaitArrays.of(robot, [gait])
    vectors = _command_vectors(robot, arrays, command)
    landing, leaving = arrays.stroke_ends(vectors)
    figure = Figure(figsize=(8, 3.6), layout="constrained")
    panels = figure.subplots(1, 2, sharey=True)
    shoulders = np.array([leg.shoulder for leg in robot.legs.values()])
    for index, name in enumerate(LEG_NAMES):
        axes = panels[0 if name.startswith("f") else 1]
        _, paws = stroke_module.sample(
            gait.stroke,
            landing[0, index],
            leaving[0, index],
            arrays.lift[0, index],
            gait.power_ratio,
        )
        # x relative to the shoulder, z relative to the body centre, in mm.
        origin = np.array([shoulders[index, 0], 0.0, 0.0])
        relative = (paws - origin) * 1000
        axes.plot(relative[:, 0], relative[:, 2], color=LEG_COLOURS[name], label=LEG_LABELS[name])
        for point, mark in ((landing[0, index], "v"), (leaving[0, index], "^")):
            position = (point - origin) * 1000
            axes.plot(
                position[0],
                position[2],
                mark,
                color=LEG_COLOURS[name],
                ms=9,
                mec="black",
                zorder=3,
            )
    figure.suptitle(
        f"{gait.name}: {gait.stroke} stroke, β = {gait.power_ratio:g} (▼ landing, ▲ leaving)"
    )
    for axes, title in zip(panels, ("front legs", "rear legs"), strict=True):
        axes.set_title(title)
        axes.margins(0.15)
        axes.set_xlabel("x forward from the shoulder (mm)")
        axes.set_aspect("equal", adjustable="datalim")
        axes.grid(alpha=0.3)
        axes.legend(fontsize=8, loc="upper right")
    panels[0].set_ylabel("z above the body centre (mm)")
    return figure


def steps(gait: Gait, robot: Robot, command: walk.Command | None = None) -> Figure:
    """The paper's Fig. 7 for this gait: each leg's maximum step, seen from above.

    For every direction of travel the curve marks the farthest landing point (half the maximum
    stroke from the stroke centre); arrows show the command's stroke vectors if one is given.
    """
    arrays = walk.GaitArrays.of(robot, [gait])
    limits = walk.step_limits(robot, arrays, directions=72)
    figure = Figure(figsize=(5.5, 6), layout="constrained")
    axes = figure.add_subplot()
    unit = np.stack((np.cos(limits.directions), np.sin(limits.directions)), axis=-1)
    centres = arrays.centres[0]
    axes.add_patch(_body_outline(robot))
    for index, name in enumerate(LEG_NAMES):
        outline = centres[index] + 0.5 * limits.length[0, index, :, None] * unit
        outline = np.vstack((outline, outline[:1])) * 1000
        axes.plot(outline[:, 1], outline[:, 0], color=LEG_COLOURS[name], label=LEG_LABELS[name])
        axes.plot(centres[index, 1] * 1000, centres[index, 0] * 1000, "+", color="black")
    if command is not None:
        vectors = walk.stroke_vectors(command.as_array()[None], arrays.centres, arrays.stance_time)
        scale = limits.scale(vectors)[0]
        for index in range(4):
            start = centres[index] * 1000
            arrow = vectors[0, index] * scale * 1000 / 2
            axes.annotate(
                "",
                xy=(start[1] + arrow[1], start[0] + arrow[0]),
                xytext=(start[1] - arrow[1], start[0] - arrow[0]),
                arrowprops={"arrowstyle": "->", "color": "black"},
            )
        axes.set_title(f"{gait.name}: max step per leg; command scaled ×{scale:.2f}")
    else:
        axes.set_title(f"{gait.name}: maximum step of each leg (landing-point reach)")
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


def _command_vectors(
    robot: Robot, arrays: walk.GaitArrays, command: walk.Command | None
) -> np.ndarray:
    if command is not None:
        vectors = walk.stroke_vectors(command.as_array()[None], arrays.centres, arrays.stance_time)
        limits = walk.step_limits(robot, arrays)
        return vectors * limits.scale(vectors)[:, None, None]
    limits = walk.step_limits(robot, arrays)
    forward = limits.length[0, :, 0]  # direction 0 is straight ahead
    vectors = np.zeros((1, 4, 2))
    vectors[0, :, 0] = 0.5 * forward
    return vectors


def _body_outline(robot: Robot) -> Rectangle:
    """The torso seen from above, in mm, drawn with the body's y across and x up."""
    length, width = (size * 1000 for size in robot.body.size[:2])
    return Rectangle((-width / 2, -length / 2), width, length, facecolor="#dddddd", ec="grey")
