# quadgait gait: ers210-trot-yaw3b
name: ers210-trot-yaw3b
description: Found by quadgait tune (omni, cmaes, seed 63) for ers210; see ers210-trot-yaw3b.report.md.
front_foot: [0.00987, 0.01561]
back_foot: [-0.01444, 0.03828]
front_height: 0.12153
back_height: 0.12061
power_ratio: 0.61382
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.18085
stroke: trapezoid
front_lift: 0.01369
back_lift: 0.01337
swing_rise: 0.15858
swing_fall: 0.1452
swing_lead: 0.04601
front_lead: 0.02056
back_lead: 0.02068
step_limit: reach
step_fraction: 0.18974
side_scale: 3.15506
turn_scale: 1.97919
