# quadgait motion: stand (docs/motions.md)
# Paws: ers210-trot's stroke centres on the floor (FH 123 mm, BH 125 mm) in the body frame,
# as quadgait.motion.standing_pose gives them.
name: stand
description: Stand in the default gait's (ers210-trot) standing pose, ready to walk.
robot: ers210
interpolation: minimum_jerk
poses:
- time: 1.25
  paws:
    fl: [0.0716, 0.0792, -0.109]
    fr: [0.0716, -0.0792, -0.109]
    rl: [-0.0643, 0.0966, -0.111]
    rr: [-0.0643, -0.0966, -0.111]
