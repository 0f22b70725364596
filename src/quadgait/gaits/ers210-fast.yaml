# quadgait gait: ers210-fast
# A fast forward trot for the simulated ERS-210, tuned on the issue-19 model under the robust
# set. Found by `quadgait tune --objective forward --robots 1 --seconds 5 --sigma 0.06 --seed
# 13` (376 trials, CMA-ES) from a gait of an earlier forward search at 0.27 of its step limit
# and a 0.233 s period (that search, with a penalty of one for one on a body short of its
# command, had commanded 428 mm/s for 249). `quadgait walk --max forward --seconds 8 --robust`
# (2026-12-20): 310 of 354 mm/s worst of the set (88%), upright; on the tuner's held-out
# conditions with varied robots 271-346 mm/s. Above the best reported real ERS-210 walk
# (296.5 mm/s), short of the issue's aim of 330. A forward gait: walked backward it falls.
# On a mixed floor with 4 mm steps at 1 ms and μ 1 with the nominal servo (`walk --max forward
# --floor mixed --floor-height 4 --seed S --timestep 0.001 --friction 1.0`, 2026-12-25) it fell
# in 3 of 8 placements (S = 4, 5, 7) and in none of 16 others (S = 8-23); ers210-trot walked
# S = 0-7. Worst of the robust set on floor seeds 0-4: 310 / 303 / 307 / 293 / 302 mm/s
# (docs/performance.md).
name: ers210-fast
description: Fast forward trot for the simulated ERS-210 (issue 19 model), tuned by
  quadgait tune forward; see docs/performance.md.
front_foot: [-0.00188, 0.00151]
back_foot: [-0.01894, 0.02792]
front_height: 0.12869
back_height: 0.12888
power_ratio: 0.52179
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.20878
stroke: trapezoid
front_lift: 0.01433
back_lift: 0.00779
swing_rise: 0.07491
swing_fall: 0.20622
swing_lead: 0.17851
front_lead: 0.01262
back_lead: 0.01908
step_limit: reach
step_fraction: 0.28498
side_scale: 0.92547
