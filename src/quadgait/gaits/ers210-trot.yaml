# quadgait gait: ers210-trot
# The ERS-210's default: an all-direction trot tuned on the issue-19 model (the servo built as a
# DC motor behind a PD on the error, 4 frames of latency) under the robust set (time steps 2 and
# 1 ms, frictions 0.6-1.2, uneven floors with ridges, steps and bumps 2-4 mm, servo gains
# ±30%, latency ±1 frame). Found by `quadgait tune --objective omni --start
# docs/tuning/ers210-trot.start.yaml --robots 1 --seconds 4 --sigma 0.05 --seed 21` (trial 111
# of 152, CMA-ES; the start: the previous ers210-trot with side_scale 3.0 and turn_scale 1.45),
# its turn_scale then raised by hand from 1.45 to 1.85 (turning alone: its body tracked 101-106%
# of turning commands up to 2.5 rad/s). `quadgait walk --max DIR --seconds 8 --robust`, worst
# of the set: docs/performance.md ("Turning and sideways on their own shares").
name: ers210-trot
description: All-direction trot for the simulated ERS-210 (issue 19 model), tuned
  by quadgait tune omni; see docs/performance.md.
front_foot: [0.01175, 0.01717]
back_foot: [-0.01357, 0.03959]
front_height: 0.11945
back_height: 0.12077
power_ratio: 0.59864
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.18029
stroke: trapezoid
front_lift: 0.01554
back_lift: 0.01339
swing_rise: 0.12438
swing_fall: 0.15964
swing_lead: 0.01841
front_lead: 0.02118
back_lead: 0.02528
step_limit: reach
step_fraction: 0.20061
side_scale: 3.36426
turn_scale: 1.85
