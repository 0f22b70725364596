# quadgait gait: ers210-forward-first
name: ers210-forward-first
description: "The first forward search on the issue-19 model: quadgait tune --objective forward --start ers210-trot (the old one) --robots 1 --seconds 3 --sigma 0.2 --seed 3, 314 trials; walked 249 of 428 mm/s (58%)."
front_foot: [0.01065, 0.00864]
back_foot: [-0.01443, 0.02696]
front_height: 0.12237
back_height: 0.12035
power_ratio: 0.51847
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.21793
stroke: trapezoid
front_lift: 0.01745
back_lift: 0.01317
swing_rise: 0.1215
swing_fall: 0.2082
swing_lead: 0.25954
front_lead: 0.02253
back_lead: 0.02508
step_limit: reach
step_fraction: 0.36763
