# quadgait motion: get-up-from-front (docs/motions.md)
# A fall forward while walking leaves the ERS-210 on its head, pitched about 70° nose down, its
# rear legs in the air (as often as on a side, in bench/bench_getup.py's falls). The front legs
# fold back under the chest and the rear legs forward, so the body tips back onto its paws;
# then it stands. Found by a random search over one key pose in the simulation, nose down
# under six of the robust conditions. Also played tail down (lying "rear").
# Linear between key poses, each move as long as its fastest joint needs at the robot file's
# recommended speed (rounded up to 10 ms): a joint moves at its limit, no faster. The last key
# pose is ers210-trot's standing pose (as `stand`), so the walk takes over at once.
name: get-up-from-front
description: 'Get up from lying nose down on the head: fold the legs under, tip back, stand.'
robot: ers210
interpolation: linear
poses:
- time: 0.51
  joints: {fl_rotator: 0.85, fl_abductor: 1.1, fl_knee: 2.13, fr_rotator: 0.85, fr_abductor: 1.1, fr_knee: 2.13,
    rl_rotator: -0.91, rl_abductor: -0.13, rl_knee: 1.53, rr_rotator: -0.91, rr_abductor: -0.13, rr_knee: 1.53}
- time: 1.02
  joints: {fl_rotator: -0.5487, fl_abductor: 0.0525, fl_knee: 1.2871, fr_rotator: -0.5487, fr_abductor: 0.0525,
    fr_knee: 1.2871, rl_rotator: -0.6495, rl_abductor: 0.3322, rl_knee: 1.3319, rr_rotator: -0.6495, rr_abductor: 0.3322,
    rr_knee: 1.3319}
