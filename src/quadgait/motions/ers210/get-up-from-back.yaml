# quadgait motion: get-up-from-back (docs/motions.md)
# Legs out, then the left legs swing forward over the body (rotators +1.8 rad, knees 1.8 rad)
# while the right legs swing back, which rolls it over its right side onto its belly; from
# there it stands straight up (a fold in between, as the side get-up does, got fewer falls up
# within 3 s: 16 of 24 against 20 replayed from the bench's falls). Turned towards its left it
# plays mirrored (get_up).
# Linear between key poses, each move as long as its fastest joint needs at the robot file's
# recommended speed (rounded up to 10 ms): a joint moves at its limit, no faster. The last key
# pose is ers210-trot's standing pose (as `stand`), so the walk takes over at once.
name: get-up-from-back
description: 'Get up from lying on the back: roll over the right side onto the belly, stand.'
robot: ers210
interpolation: linear
poses:
- time: 0.23
  joints: {fl_rotator: -0.2356, fl_abductor: 0.1077, fl_knee: 0.8333, fr_rotator: -0.2356, fr_abductor: 0.1077,
    fr_knee: 0.8333, rl_rotator: -0.5122, rl_abductor: 0.1653, rl_knee: 0.7097, rr_rotator: -0.5122, rr_abductor: 0.1653,
    rr_knee: 0.7097}
- time: 1.06
  joints: {fl_rotator: 1.8, fl_abductor: -0.19, fl_knee: 1.8, fr_rotator: 1.6, fr_abductor: -0.19, fr_knee: 0.6,
    rl_rotator: 1.8, rl_abductor: -0.19, rl_knee: 1.8, rr_rotator: 1.6, rr_abductor: -0.19, rr_knee: 0.6}
- time: 1.94
  joints: {fl_rotator: -0.5487, fl_abductor: 0.0525, fl_knee: 1.2871, fr_rotator: -0.5487, fr_abductor: 0.0525,
    fr_knee: 1.2871, rl_rotator: -0.6495, rl_abductor: 0.3322, rl_knee: 1.3319, rr_rotator: -0.6495, rr_abductor: 0.3322,
    rr_knee: 1.3319}
