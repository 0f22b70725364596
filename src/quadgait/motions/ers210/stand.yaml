# quadgait motion: stand (docs/motions.md)
# Paws: ers210-trot's stroke centres on the floor (FH 134 mm, BH 144 mm) in the body frame,
# as quadgait.motion.standing_pose gives them.
name: stand
description: Stand in the default gait's (ers210-trot) standing pose, ready to walk.
robot: ers210
interpolation: minimum_jerk
poses:
- time: 1.25
  paws:
    fl: [0.0834, 0.0839, -0.1184]
    fr: [0.0834, -0.0839, -0.1184]
    rl: [-0.044, 0.0921, -0.1295]
    rr: [-0.044, -0.0921, -0.1295]
