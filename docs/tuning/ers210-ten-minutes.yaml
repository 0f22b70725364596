# quadgait gait: ers210-ten-minutes
name: ers210-ten-minutes
description: Found by quadgait tune (forward, cmaes, seed 0) for ers210; see ers210-ten-minutes.report.md.
front_foot: [9.0e-05, 0.00654]
back_foot: [-0.01529, 0.03109]
front_height: 0.13241
back_height: 0.13344
power_ratio: 0.49569
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.24945
stroke: trapezoid
front_lift: 0.01168
back_lift: 0.00941
swing_rise: 0.16681
swing_fall: 0.1673
swing_lead: 0.12948
front_lead: 0.02247
back_lead: 0.02446
step_limit: reach
step_fraction: 0.26968
side_scale: 0.59134
turn_scale: 1.28753
