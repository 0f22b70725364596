# quadgait gait: ers210-trot
name: ers210-trot-start
description: All-direction trot for the simulated ERS-210 (issue 19 model), tuned
  by quadgait tune omni; see docs/performance.md.
front_foot: [0.01053, 0.02001]
back_foot: [-0.00646, 0.03736]
front_height: 0.12317
back_height: 0.1249
power_ratio: 0.56409
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.20569
stroke: trapezoid
front_lift: 0.01544
back_lift: 0.01076
swing_rise: 0.09105
swing_fall: 0.22468
swing_lead: 0.01961
front_lead: 0.02224
back_lead: 0.02631
step_limit: reach
step_fraction: 0.22706
side_scale: 3.0
turn_scale: 1.45
