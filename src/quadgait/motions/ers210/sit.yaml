# quadgait motion: sit (docs/motions.md)
# The body pitched 30° nose up with its rear bottom edge on the floor; front paws on the floor
# ahead of the rear, rear paws folded beside the hips.
name: sit
description: "Sit: rear end on the floor, front legs straight, body pitched about 30° nose up."
robot: ers210
interpolation: minimum_jerk
poses:
- time: 1.25
  paws:
    fl: [0.0202, 0.085, -0.085]
    fr: [0.0202, -0.085, -0.085]
    rl: [-0.0307, 0.085, -0.0532]
    rr: [-0.0307, -0.085, -0.0532]
