"""How does the body stand, and where is a paw target as seen from its own leg?

The gait's front and back shoulder heights FH, BH (paper §5) set the body's height and pitch.
Strokes are planned in the *level frame*: origin at the body centre (the middle of the four
shoulders), x forward along the body's heading, y left, z up, not pitched; the floor is the plane
z = −(body height). This module turns a paw position in the level frame into the leg frame that
`quadgait.kinematics` uses (x forward — or backward for a mirrored leg — y outward, z up, origin
on the leg's first joint axis):

    p_body = Rᵀ(pitch) · p_level          (undo the body's pitch)
    p_leg  = D · (p_body − shoulder)      (D = diag(±1 for mirror_x, side, 1))

Both steps are folded into one affine map per leg, computed once per gait.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadgait.robots import Robot


def body_pitch_and_height(robot: Robot, front_height: float, back_height: float):
    """Pitch (rad, REP-103: positive = nose down) and body-centre height (m) from FH and BH.

    FH and BH are the heights of the front and rear shoulders' first joint axes above the floor.
    Arrays broadcast.
    """
    shoulders = np.array([leg.shoulder for leg in robot.legs.values()])
    front_x = shoulders[:2, 0].mean()
    rear_x = shoulders[2:, 0].mean()
    front_z = shoulders[:2, 2].mean()
    rear_z = shoulders[2:, 2].mean()
    front_height = np.asarray(front_height, dtype=float)
    back_height = np.asarray(back_height, dtype=float)
    # With pitch θ, a shoulder at (x, z) in the body sits at height h + z cos θ − x sin θ.
    # Solve FH − BH = (front_z − rear_z) cos θ − (front_x − rear_x) sin θ; z offsets are small,
    # so take the level-shoulder solution and correct it once.
    span = front_x - rear_x
    pitch = np.arcsin(np.clip((back_height - front_height) / span, -1.0, 1.0))
    if front_z != rear_z:
        offset = (front_z - rear_z) * np.cos(pitch)
        pitch = np.arcsin(np.clip((back_height - front_height + offset) / span, -1.0, 1.0))
    height = front_height - front_z * np.cos(pitch) + front_x * np.sin(pitch)
    return pitch, height


def rotation_y(angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about +y (REP-103 pitch)."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    zero, one = np.zeros_like(c), np.ones_like(c)
    return np.stack(
        (np.stack((c, zero, s), -1), np.stack((zero, one, zero), -1), np.stack((-s, zero, c), -1)),
        -2,
    )


def yaw_roll_pitch(quaternions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Z-Y-X Euler angles (yaw, pitch, roll order as REP-103) of quaternions (..., 4) w x y z."""
    w, x, y, z = (quaternions[..., i] for i in range(4))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return yaw, roll, pitch


def quaternion(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray = 0.0) -> np.ndarray:
    """Quaternions (..., 4) w x y z of Z-Y-X Euler angles: the inverse of `yaw_roll_pitch`."""
    half = [np.asarray(angle, dtype=float) / 2 for angle in (yaw, pitch, roll)]
    (cy, sy), (cp, sp), (cr, sr) = ((np.cos(a), np.sin(a)) for a in half)
    return np.stack(
        (
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ),
        -1,
    )


@dataclass(frozen=True)
class Posture:
    """The body's stance for a batch of gaits: shapes (N,) or (N, 4, ...), legs fl, fr, rl, rr.

    ``to_leg`` (N, 4, 3, 3) and ``offset`` (N, 4, 3) map level-frame paw positions into each
    leg's frame; ``neutral`` (N, 4, 3) is each stroke's centre on the floor in the level frame.
    """

    pitch: np.ndarray
    height: np.ndarray
    to_leg: np.ndarray
    offset: np.ndarray
    neutral: np.ndarray
    floor: np.ndarray

    @classmethod
    def of(
        cls,
        robot: Robot,
        front_height: np.ndarray,
        back_height: np.ndarray,
        front_foot: np.ndarray,
        back_foot: np.ndarray,
    ) -> Posture:
        """Posture for N gaits: heights (N,), foot positions (N, 2) relative to the shoulders."""
        pitch, height = body_pitch_and_height(robot, front_height, back_height)
        pitch, height = np.atleast_1d(pitch), np.atleast_1d(height)
        legs = list(robot.legs.values())
        shoulders = np.array([leg.shoulder for leg in legs])  # (4, 3)
        side = np.array([leg.side for leg in legs], dtype=float)
        mirror = np.array([-1.0 if leg.mirror_x else 1.0 for leg in legs])
        flip = np.stack((mirror, side, np.ones(4)), axis=-1)  # (4, 3): the diagonal of D
        rotation = rotation_y(pitch)  # (N, 3, 3) body -> level
        to_leg = flip[None, :, :, None] * np.swapaxes(rotation, -1, -2)[:, None]  # D Rᵀ
        offset = -flip * shoulders  # (4, 3): −D s
        offset = np.broadcast_to(offset, (len(pitch), 4, 3)).copy()
        # Stroke centres: below each shoulder as the pitched body places it, moved by the foot
        # position (y outward, so mirrored on the right side).
        shoulders_level = np.einsum("nij,lj->nli", rotation, shoulders)  # (N, 4, 3)
        feet = np.concatenate(
            (
                np.broadcast_to(np.atleast_2d(front_foot)[:, None], (len(pitch), 2, 2)),
                np.broadcast_to(np.atleast_2d(back_foot)[:, None], (len(pitch), 2, 2)),
            ),
            axis=1,
        )  # (N, 4, 2)
        floor = -height + robot.paw_radius  # paw centre height in the level frame
        neutral = np.empty((len(pitch), 4, 3))
        neutral[..., 0] = shoulders_level[..., 0] + feet[..., 0]
        neutral[..., 1] = shoulders_level[..., 1] + side * feet[..., 1]
        neutral[..., 2] = floor[:, None]
        return cls(pitch, height, to_leg, offset, neutral, floor)

    def leg_frame(self, paw_level: np.ndarray) -> np.ndarray:
        """Paw positions (N, ..., 4, 3) in the level frame -> each leg's own frame."""
        extra = paw_level.ndim - 3
        if extra == 0:  # the motion frame's case: no reshaping
            return (self.to_leg @ paw_level[..., None])[..., 0] + self.offset
        index = (slice(None),) + (None,) * extra
        return (self.to_leg[index] @ paw_level[..., None])[..., 0] + self.offset[index]

    def level_frame(self, paw_leg: np.ndarray) -> np.ndarray:
        """Paw positions (N, ..., 4, 3) in each leg's own frame -> the level frame: the inverse
        of `leg_frame` (`to_leg`, a reflection times a rotation, is orthogonal)."""
        index = (slice(None),) + (None,) * (paw_leg.ndim - 3)
        back = np.swapaxes(self.to_leg, -1, -2)[index]
        return (back @ (paw_leg - self.offset[index])[..., None])[..., 0]

    def leg_frame_direction(self, vector_level: np.ndarray) -> np.ndarray:
        """Vectors (N, 4, 3) in the level frame (a step, a velocity, a force) -> each leg's frame.

        The rotation and mirroring of `leg_frame` without its offset: directions, not points.
        """
        return (self.to_leg @ vector_level[..., None])[..., 0]
