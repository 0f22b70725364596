# quadgait gait: ers210-trot-yaw3
name: ers210-trot-yaw3
description: Found by quadgait tune (omni, cmaes, seed 62) for ers210; see ers210-trot-yaw3.report.md.
front_foot: [0.00831, 0.01204]
back_foot: [-0.02065, 0.03744]
front_height: 0.12104
back_height: 0.11538
power_ratio: 0.59378
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.19495
stroke: trapezoid
front_lift: 0.01383
back_lift: 0.01667
swing_rise: 0.15427
swing_fall: 0.17787
swing_lead: 0.05235
front_lead: 0.0204
back_lead: 0.0186
step_limit: reach
step_fraction: 0.19403
side_scale: 3.21334
turn_scale: 1.80638
