# quadgait gait: ers210-slow-honest
# A slow but honest trot (about 0.15 m/s forward, swing contact under 8%): the best of a first
# 1000-trial search while designing issue 9, kept to start tuner comparisons from, as Kohl &
# Stone started from a working walk of under 150 mm/s.
name: ers210-slow-honest
description: Slow honest trapezoid trot, a start for tuner comparisons.
front_foot: [-0.0034, 0.0111]
back_foot: [0.0057, 0.0379]
front_height: 0.129
back_height: 0.119
power_ratio: 0.628
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.391
stroke: trapezoid
front_lift: 0.0081
back_lift: 0.021
swing_rise: 0.279
swing_fall: 0.454
swing_lead: 0.184
front_lead: 0.002
back_lead: 0.002
step_limit: reach
step_fraction: 0.326
