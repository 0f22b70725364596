# quadgait motion: stand (docs/motions.md)
# Paws: go1-fast's stroke centres on the floor (FH 263 mm, BH 269 mm) in the body frame,
# as quadgait.motion.standing_pose gives them.
name: stand
description: Stand in the default gait's (go1-fast) standing pose, ready to walk.
robot: go1
interpolation: minimum_jerk
poses:
- time: 1.5
  paws:
    fl: [0.1893, 0.1162, -0.2427]
    fr: [0.1893, -0.1162, -0.2427]
    rl: [-0.2238, 0.1254, -0.2491]
    rr: [-0.2238, -0.1254, -0.2491]
