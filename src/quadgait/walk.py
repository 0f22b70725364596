"""How does a walk command become each leg's stroke? (paper §6, Fig. 6)

A walk command (vx, vy, wz) — m/s forward, m/s left, rad/s counter-clockwise, as a ROS Twist
(`quadgait.command`) — becomes for each leg a *stroke vector*: how far the paw travels relative
to the ground frame of the body during one stance, pointing the way the body moves. It is the
vector sum of three parts (the paper's Fig. 6): forward (vx, 0), sideways (0, vy), and turning,
tangent to the circle about the body centre through the leg's stroke centre:
wz × r = (−wz r_y, wz r_x). Each part is a velocity; times the stance time β·T it is a length.
So a commanded speed means something:

    stroke vector = (v + wz × r) · β · T

The paper's own signs (forward, right sideways and right turn positive) map to (vx, −vy, −wz).

How long a stroke each leg can make (the paper's Fig. 7), and the scaling of a command into
those limits, is `quadgait.feasibility`'s question.
"""

from __future__ import annotations

import numpy as np


def stroke_parts(command: np.ndarray, centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """The three parts of each leg's stroke vector (Fig. 6): (..., 3 parts, 4 legs, 2) m.

    command (..., 3), centres (..., 4, ≥2) stroke centres in the level frame (m), stance_time
    (...) s. Part 0 is forward, 1 sideways, 2 turning.
    """
    command = np.asarray(command, dtype=float)
    t = np.asarray(stance_time, dtype=float)[..., None]
    vx, vy, wz = (command[..., i : i + 1] * t for i in range(3))  # (..., 1) each
    zeros = np.zeros_like(centres[..., 0])
    forward = np.stack((vx + zeros, zeros), axis=-1)
    sideways = np.stack((zeros, vy + zeros), axis=-1)
    turning = np.stack((-wz * centres[..., 1], wz * centres[..., 0]), axis=-1)
    return np.stack((forward, sideways, turning), axis=-3)


def stroke_vectors(command: np.ndarray, centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """Each leg's stroke vector (..., 4, 2) m: (v + wz × r) · stance time, the parts' sum."""
    command = np.asarray(command, dtype=float)
    t = np.asarray(stance_time, dtype=float)[..., None]
    vx, vy, wz = command[..., 0:1], command[..., 1:2], command[..., 2:3]
    x = (vx - wz * centres[..., 1]) * t
    y = (vy + wz * centres[..., 0]) * t
    return np.stack((x, y), axis=-1)


def stroke_map(centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """The linear map from a command to the legs' stroke vectors, (..., 3, 8).

    `command @ stroke_map(...)` (for one gait; batched, `command[:, None] @ map`) gives the x of
    the stroke vectors of legs fl, fr, rl, rr, then their y: `stroke_vectors` as one product,
    for a caller that changes the command every frame.
    """
    unit = np.eye(3).reshape(3, *(1,) * (np.ndim(stance_time)), 3)
    vectors = stroke_vectors(unit, centres, stance_time)  # (3, ..., 4, 2)
    rows = np.moveaxis(vectors, 0, -3)  # (..., 3, 4, 2)
    return np.ascontiguousarray(np.swapaxes(rows, -1, -2).reshape(*rows.shape[:-2], 8))


def body_velocity(vectors: np.ndarray, centres: np.ndarray, stance_time: np.ndarray) -> np.ndarray:
    """The command (..., 3) whose stroke vectors best match `vectors` (least squares).

    The inverse of `stroke_vectors`: exact for vectors it produced.
    """
    t = np.asarray(stance_time, dtype=float)[..., None, None]
    velocity = np.asarray(vectors) / np.where(t > 0, t, np.inf)  # (..., 4, 2)
    rx, ry = centres[..., 0], centres[..., 1]
    # Unknowns (vx, vy, wz): vx − wz·ry = u_x, vy + wz·rx = u_y for each leg.
    mean_x, mean_y = rx.mean(-1), ry.mean(-1)
    dx, dy = rx - mean_x[..., None], ry - mean_y[..., None]
    ux, uy = velocity[..., 0], velocity[..., 1]
    wz = ((ux - ux.mean(-1)[..., None]) * -dy + (uy - uy.mean(-1)[..., None]) * dx).sum(-1)
    wz = wz / np.maximum((dx * dx + dy * dy).sum(-1), 1e-12)
    vx = ux.mean(-1) + wz * mean_y
    vy = uy.mean(-1) - wz * mean_x
    return np.stack((vx, vy, wz), axis=-1)
