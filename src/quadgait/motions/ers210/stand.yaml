# quadgait motion: stand (docs/motions.md)
# Paws: ers210-trot's stroke centres on the floor (FH 119 mm, BH 121 mm) in the body frame,
# as quadgait.motion.standing_pose gives them.
name: stand
description: Stand in the default gait's (ers210-trot) standing pose, ready to walk.
robot: ers210
interpolation: minimum_jerk
poses:
- time: 1.25
  paws:
    fl: [0.0724, 0.0764, -0.1053]
    fr: [0.0724, -0.0764, -0.1053]
    rl: [-0.0719, 0.0988, -0.1069]
    rr: [-0.0719, -0.0988, -0.1069]
