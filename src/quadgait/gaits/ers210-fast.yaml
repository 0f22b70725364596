# quadgait gait: ers210-fast
# The fastest honest forward trot quadgait tune has found for the simulated ERS-210 (issue 9):
# swing paws off the floor, upright, no joint past its motor's limits, on robots the search
# never saw. Found in three runs of `quadgait tune --objective forward` (CMA-ES), each starting
# from the last one's best: 1 000 trials from a hand-made trapezoid trot, 1 500 trials
# refining it (3 robots a trial: its best 224 mm/s fell on 2 of 4 fresh robots whose centre of
# mass sat 3-4 mm further forward), then 700 trials with 6 robots a trial and a 12° tilt
# limit, the result chosen among the 8 best on 6 fresh robots. docs/tuning/ holds its report.
# Measured (quadgait walk --gait ers210-fast --max forward --seconds 8 --robust): 186 mm/s,
# swing contact 4.5%, roll/pitch max 4.4°/9.5°; verified on 4 fresh robots x 4 unseen physics
# conditions: 183 mm/s worst, swing contact 6.9%. Short of the paper's 224 mm/s and of the
# 296.5 mm/s target: see docs/performance.md for what limits it.
name: ers210-fast
description: Fast honest forward trot tuned in simulation (quadgait tune forward); see docs/tuning/ers210-fast.report.md.
front_foot: [-0.00815, -0.0008]
back_foot: [0.00718, 0.03413]
front_height: 0.13381
back_height: 0.12626
power_ratio: 0.61056
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.34775
stroke: trapezoid
front_lift: 0.00546
back_lift: 0.02692
swing_rise: 0.17744
swing_fall: 0.45284
swing_lead: 0.24839
front_lead: 0.01168
back_lead: 0.00954
step_limit: reach
step_fraction: 0.47339
