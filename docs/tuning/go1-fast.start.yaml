# quadgait gait: go1-fast
# A fast honest forward trot for the simulated Unitree Go1 (issue 19 retune, on uneven floors laid
# to the end of each run: quadgait.sim.floor). Found by `quadgait tune --robot go1 --objective
# forward --start <the issue-9 go1-fast> --robots 1 --seconds 4 --jobs 2 --trials 160 --sigma
# 0.15 --finalists 3 --seed 22` (trial 66, chosen on 6 fresh robots; 596 s); a second search
# from it with 3 robots a trial (`--robots 3 --trials 120 --sigma 0.1 --seed 23`, 1101 s) kept
# it (trial 0) as the best on fresh robots. At its step fraction of 0.593 (1.56 m/s commanded)
# it fell in 3 of the 16 verification runs of that second search, so its step fraction was set
# to 0.5 (1.32 m/s commanded): upright in all 32 verification runs of two seeds (docs/
# performance.md, "The Go1 on floors that reach").
name: go1-fast-start
description: Fast honest forward trot for the Go1 (issue 19 model, uneven floors), tuned in
  simulation; see docs/performance.md.
front_foot: [-0.0002, 0.06729]
back_foot: [-0.02178, 0.0537]
front_height: 0.29729
back_height: 0.2921
power_ratio: 0.49011
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.24988
stroke: trapezoid
front_lift: 0.0513
back_lift: 0.05373
swing_rise: 0.40003
swing_fall: 0.16857
swing_lead: 0.09666
front_lead: 0.03129
back_lead: 0.01581
step_limit: joint_speed
step_fraction: 0.5
side_scale: 0.4
turn_scale: 0.5
