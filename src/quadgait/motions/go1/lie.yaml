# quadgait motion: lie (docs/motions.md)
# Body centre 70 mm up (the trunk is 114 mm tall): legs folded under the body, knees back, paws
# 70 mm behind the hips and 50 mm below the body's centre.
name: lie
description: Lie down low, legs folded under the body, knees back.
robot: go1
interpolation: minimum_jerk
poses:
- time: 2.0
  paws:
    fl: [0.1181, 0.125, -0.05]
    fr: [0.1181, -0.125, -0.05]
    rl: [-0.2581, 0.125, -0.05]
    rr: [-0.2581, -0.125, -0.05]
