# quadgait gait: ers210-hand-trapezoid
# A hand-made trapezoid trot (reach-limited) to start tuner comparisons from: it walks about
# 0.19 m/s forward but drags its swing paws (27% of swing time). Made while designing issue 9.
name: ers210-hand-trapezoid
description: Hand-made trapezoid trot, a start for tuner comparisons.
front_foot: [0.0003, 0.019]
back_foot: [0.0166, 0.0352]
front_height: 0.1177
back_height: 0.1195
power_ratio: 0.468
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.35
stroke: trapezoid
front_lift: 0.01
back_lift: 0.01
swing_rise: 0.08
swing_fall: 0.3
swing_lead: 0.0
step_limit: reach
step_fraction: 0.4
