# quadgait gait: ers210-trot-yaw
name: ers210-trot-yaw
description: Found by quadgait tune (omni, cmaes, seed 61) for ers210; see ers210-trot-yaw.report.md.
front_foot: [0.01076, 0.01883]
back_foot: [-0.01301, 0.03782]
front_height: 0.1201
back_height: 0.12062
power_ratio: 0.58372
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.19984
stroke: trapezoid
front_lift: 0.01403
back_lift: 0.01483
swing_rise: 0.14831
swing_fall: 0.17255
swing_lead: 0.06837
front_lead: 0.02015
back_lead: 0.02647
step_limit: reach
step_fraction: 0.21295
side_scale: 3.47348
turn_scale: 1.74239
