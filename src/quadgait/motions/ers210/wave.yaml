# quadgait motion: wave (docs/motions.md)
# Sit (as `sit`), raise fl forward and up, swing its abductor out and in three times, sit.
name: wave
description: Sit and wave the front-left paw three times, then sit.
robot: ers210
interpolation: cubic
poses:
- time: 1.25
  joints: {fl_rotator: -1.2566, fl_abductor: 0.2015, fl_knee: 1.5568, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 2.65
  joints: {fl_rotator: 1.3, fl_abductor: 0.3, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 3.1
  joints: {fl_rotator: 1.3, fl_abductor: 1.0, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 3.55
  joints: {fl_rotator: 1.3, fl_abductor: 0.3, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 4.0
  joints: {fl_rotator: 1.3, fl_abductor: 1.0, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 4.45
  joints: {fl_rotator: 1.3, fl_abductor: 0.3, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 4.9
  joints: {fl_rotator: 1.3, fl_abductor: 1.0, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 5.35
  joints: {fl_rotator: 1.3, fl_abductor: 0.3, fl_knee: 0.4, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
- time: 6.75
  joints: {fl_rotator: -1.2566, fl_abductor: 0.2015, fl_knee: 1.5568, fr_rotator: -1.2566, fr_abductor: 0.2015,
    fr_knee: 1.5568, rl_rotator: -1.9136, rl_abductor: 0.9527, rl_knee: 2.2478, rr_rotator: -1.9136, rr_abductor: 0.9527,
    rr_knee: 2.2478}
