# quadgait motion: stand (docs/motions.md)
# Paws: go1-trot's stroke centres on the floor (FH 300 mm, BH 300 mm) in the body frame,
# as quadgait.motion.standing_pose gives them.
name: stand
description: Stand in the default gait's (go1-trot) standing pose, ready to walk.
robot: go1
interpolation: minimum_jerk
poses:
- time: 1.5
  paws:
    fl: [0.1881, 0.1268, -0.28]
    fr: [0.1881, -0.1268, -0.28]
    rl: [-0.1881, 0.1268, -0.28]
    rr: [-0.1881, -0.1268, -0.28]
