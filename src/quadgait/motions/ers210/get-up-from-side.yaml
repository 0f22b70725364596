# quadgait motion: get-up-from-side (docs/motions.md)
# For a robot on its right side (rolled about +90°); on its left side play it mirrored
# (quadgait.motion.mirror, get_up). Found by a search over leg poses in the simulation:
# the lower legs swing back (rotators +1.6 rad) so the body tips onto its belly, and from there
# it stands straight up (a fold under the belly in between, as `lie`, got fewer falls up within
# 3 s: 34 of 44 against 40 replayed from the bench's falls).
# Linear between key poses, each move as long as its fastest joint needs at the robot file's
# recommended speed (rounded up to 10 ms): a joint moves at its limit, no faster. The last key
# pose is ers210-trot's standing pose (as `stand`), so the walk takes over at once.
name: get-up-from-side
description: 'Get up from lying on the right side: roll onto the belly, stand.'
robot: ers210
interpolation: linear
poses:
- time: 0.81
  joints: {fl_rotator: 0.0, fl_abductor: -0.19, fl_knee: 1.0, fr_rotator: 1.6, fr_abductor: -0.19, fr_knee: 0.6,
    rl_rotator: 0.0, rl_abductor: -0.19, rl_knee: 1.0, rr_rotator: 1.6, rr_abductor: -0.19, rr_knee: 0.6}
- time: 1.62
  joints: {fl_rotator: -0.5487, fl_abductor: 0.0525, fl_knee: 1.2871, fr_rotator: -0.5487, fr_abductor: 0.0525,
    fr_knee: 1.2871, rl_rotator: -0.6495, rl_abductor: 0.3322, rl_knee: 1.3319, rr_rotator: -0.6495, rr_abductor: 0.3322,
    rr_knee: 1.3319}
