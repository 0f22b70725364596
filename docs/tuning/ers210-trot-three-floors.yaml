# quadgait gait: ers210-trot-three-floors
name: ers210-trot-three-floors
description: Found by quadgait tune (omni, cmaes, seed 31) for ers210; see ers210-trot-three-floors.report.md; not shipped (docs/performance.md, issue 19, 2026-12-24).
front_foot: [0.00918, 0.01513]
back_foot: [-0.01658, 0.03484]
front_height: 0.12186
back_height: 0.11859
power_ratio: 0.65765
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.17953
stroke: trapezoid
front_lift: 0.01679
back_lift: 0.01467
swing_rise: 0.13027
swing_fall: 0.13295
swing_lead: 0.04056
front_lead: 0.01936
back_lead: 0.02375
step_limit: reach
step_fraction: 0.18322
side_scale: 3.50456
turn_scale: 1.98784
