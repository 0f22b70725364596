# quadgait gait: ers210-fast-start
name: ers210-fast-start
description: "ers210-forward-first at step_fraction 0.27 and period 0.2332 s (a scan over both: 265 mm/s worst of the robust set, 90% of its command); the start of ers210-fast's search."
front_foot: [0.01065, 0.00864]
back_foot: [-0.01443, 0.02696]
front_height: 0.12237
back_height: 0.12035
power_ratio: 0.51847
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.2332
stroke: trapezoid
front_lift: 0.01745
back_lift: 0.01317
swing_rise: 0.1215
swing_fall: 0.2082
swing_lead: 0.25954
front_lead: 0.02253
back_lead: 0.02508
step_limit: reach
step_fraction: 0.27
side_scale: 1.0
