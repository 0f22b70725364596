# quadgait motion: get-up-from-back (docs/motions.md)
# Legs out first (the standing pose's angles), then the left legs fold forward over the body
# (rotators +1.8 rad, knees 2.5 rad) and tip it onto its right side; from there as
# get-up-from-side.
name: get-up-from-back
description: 'Get up from lying on the back: roll onto the right side, then as get-up-from-side.'
robot: ers210
interpolation: minimum_jerk
poses:
- time: 0.85
  joints: &id003 {fl_rotator: -0.2356, fl_abductor: 0.1077, fl_knee: 0.8333, fr_rotator: -0.2356, fr_abductor: 0.1077,
    fr_knee: 0.8333, rl_rotator: -0.5122, rl_abductor: 0.1653, rl_knee: 0.7097, rr_rotator: -0.5122, rr_abductor: 0.1653,
    rr_knee: 0.7097}
- time: 2.45
  joints: &id001 {fl_rotator: 1.8, fl_abductor: -0.19, fl_knee: 2.5, fr_rotator: 0.0, fr_abductor: -0.19,
    fr_knee: -0.4, rl_rotator: 1.8, rl_abductor: -0.19, rl_knee: 2.5, rr_rotator: 0.0, rr_abductor: -0.19,
    rr_knee: -0.4}
- time: 3.3
  joints: *id001
- time: 4.8
  joints: &id002 {fl_rotator: 0.0, fl_abductor: -0.19, fl_knee: 1.0, fr_rotator: 1.6, fr_abductor: -0.19,
    fr_knee: 0.6, rl_rotator: 0.0, rl_abductor: -0.19, rl_knee: 1.0, rr_rotator: 1.6, rr_abductor: -0.19,
    rr_knee: 0.6}
- time: 5.5
  joints: *id002
- time: 6.7
  joints: {fl_rotator: 0.0623, fl_abductor: 0.4679, fl_knee: 2.1083, fr_rotator: 0.0623, fr_abductor: 0.4679,
    fr_knee: 2.1083, rl_rotator: -0.0615, rl_abductor: 0.163, rl_knee: 2.2061, rr_rotator: -0.0615, rr_abductor: 0.163,
    rr_knee: 2.2061}
- time: 8.4
  joints: *id003
