# quadgait motion: get-up-from-side (docs/motions.md)
# For a robot on its right side (roll about +90°); on its left side play it mirrored
# (quadgait.motion.mirror, get_up). Found by a search over leg poses in the simulation:
# the lower legs reach fore and aft (rotators +1.6 rad) so the body can tip onto its belly,
# then the legs fold under it (as `lie`) and push it up to `stand`'s pose.
name: get-up-from-side
description: "Get up from lying on the right side (rolled +90°): roll onto the belly, fold, stand."
robot: ers210
interpolation: minimum_jerk
poses:
- time: 1.45
  joints: &id001 {fl_rotator: 0.0, fl_abductor: -0.19, fl_knee: 1.0, fr_rotator: 1.6, fr_abductor: -0.19,
    fr_knee: 0.6, rl_rotator: 0.0, rl_abductor: -0.19, rl_knee: 1.0, rr_rotator: 1.6, rr_abductor: -0.19,
    rr_knee: 0.6}
- time: 2.1
  joints: *id001
- time: 3.25
  joints: {fl_rotator: 0.0623, fl_abductor: 0.4679, fl_knee: 2.1083, fr_rotator: 0.0623, fr_abductor: 0.4679,
    fr_knee: 2.1083, rl_rotator: -0.0615, rl_abductor: 0.163, rl_knee: 2.2061, rr_rotator: -0.0615, rr_abductor: 0.163,
    rr_knee: 2.2061}
- time: 4.9
  joints: {fl_rotator: -0.2356, fl_abductor: 0.1077, fl_knee: 0.8333, fr_rotator: -0.2356, fr_abductor: 0.1077,
    fr_knee: 0.8333, rl_rotator: -0.5122, rl_abductor: 0.1653, rl_knee: 0.7097, rr_rotator: -0.5122, rr_abductor: 0.1653,
    rr_knee: 0.7097}
