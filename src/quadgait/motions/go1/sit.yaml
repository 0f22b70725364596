# quadgait motion: sit (docs/motions.md)
# Planned for the body pitched 25° nose up with its rear bottom edge on the floor: front paws on
# the floor under the front shoulders, rear paws on the floor under the body, legs folded.
name: sit
description: "Sit: rear end down, front legs straight, body pitched about 25° nose up."
robot: go1
interpolation: minimum_jerk
poses:
- time: 2.0
  paws:
    fl: [0.1075, 0.12, -0.1728]
    fr: [0.1075, -0.12, -0.1728]
    rl: [-0.1127, 0.13, -0.0701]
    rr: [-0.1127, -0.13, -0.0701]
