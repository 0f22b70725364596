# quadgait gait: go1-fast
# A fast honest forward trot for the simulated Unitree Go1 (issue 9): the shipped go1-trot
# falls at the 2.5 m/s its step limits allow. Found by `quadgait tune --robot go1 --objective
# forward --trials 400` (CMA-ES from go1-trot, 3 robots a trial, the result chosen among the 8
# best on 6 fresh robots); its report is docs/tuning/go1-fast.report.md. Verified on 4 fresh
# robots x 4 unseen physics conditions: 2.17 m/s worst, swing contact 4.8%, roll/pitch max
# 6.6°/5.6°, no joint past its motor's limits. quadgait walk --robot go1 --gait go1-fast --max
# forward --seconds 8 --robust: 2.28 m/s, swing contact 2.9%; its loaded paws slide at 0.55 m/s.
name: go1-fast
description: Fast honest forward trot for the Go1, tuned in simulation; see docs/tuning/go1-fast.report.md.
front_foot: [-0.00256, 0.06948]
back_foot: [-0.03955, 0.07864]
front_height: 0.26265
back_height: 0.26853
power_ratio: 0.41798
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.23542
stroke: trapezoid
front_lift: 0.06206
back_lift: 0.05762
swing_rise: 0.27801
swing_fall: 0.20027
swing_lead: 0.04803
front_lead: 0.0287
back_lead: 0.0202
step_limit: joint_speed
step_fraction: 0.76056
