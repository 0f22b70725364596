# quadgait gait: ers210-trot
# An honest all-direction trot for the simulated ERS-210, tuned by `quadgait tune --objective
# omni --trials 400` (CMA-ES; every trial walks forward, backward, sideways and turning at its
# largest command on 3 robots x 4 physics conditions; scored by the least share of the paper's
# figure; the result chosen among the 8 best on 6 fresh robots). Its report is
# docs/tuning/ers210-trot.report.md. Verified on 4 fresh robots x 4 unseen physics conditions
# (worst run): forward 88 mm/s, backward 109 mm/s, sideways 119 mm/s, turning 1.05 rad/s,
# swing contact 0.5-7.2%, roll/pitch within 1.2°/6.3°. The trot this replaces (issue 3, 169
# mm/s forward) dragged its swing paws on the floor 40-45% of swing time. Short of the paper's
# 224/224/200 mm/s and 2.2 rad/s: see docs/performance.md for what limits it.
name: ers210-trot
description: Honest trot in all four directions, tuned in simulation (quadgait tune omni); see docs/tuning/ers210-trot.report.md.
front_foot: [0.01346, 0.02465]
back_foot: [0.00415, 0.03291]
front_height: 0.13403
back_height: 0.1444
power_ratio: 0.6604
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.20357
stroke: trapezoid
front_lift: 0.01572
back_lift: 0.02152
swing_rise: 0.28415
swing_fall: 0.32068
swing_lead: 0.47711
front_lead: 0.03091
back_lead: 0.03805
step_limit: reach
step_fraction: 0.28466
