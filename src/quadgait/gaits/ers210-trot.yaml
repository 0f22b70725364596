# quadgait gait: ers210-trot
# The ERS-210's default: an all-direction trot tuned on the issue-19 model (the servo built as a
# DC motor behind a PD on the error, 4 frames of latency) under the robust set (time steps 2 and
# 1 ms, frictions 0.6-1.2, uneven floors with ridges, steps and bumps 2-4 mm, servo gains
# ±30%, latency ±1 frame). Found by `quadgait tune --objective omni --robots 1 --seconds 4
# --sigma 0.05 --seed 17` (120 trials, CMA-ES) from a hand-made start: the forward search's
# gait below (ers210-fast's family) with its swing rising at lift-off (swing_lead 0: walked
# backward, an early rise held it to 38% of its command), wider stroke centres and side_scale
# 2.5. `quadgait walk --max DIR --seconds 8 --robust`, worst of the set (2026-12-20): forward
# 218 of 253 mm/s, backward 199 of 269, sideways 132 of 177, turning 1.53 of 1.51 rad/s; short
# of the paper's 224 / 224 / 200 mm/s and 2.2 rad/s, and backward and sideways under 80% of
# their commands: docs/performance.md says what limits them.
name: ers210-trot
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
side_scale: 2.26505
