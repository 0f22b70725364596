# quadgait gait: ers210-trot-start
name: ers210-trot-start
description: "ers210-forward-first at step_fraction 0.27, period 0.2332 s, swing_lead 0, stroke centres 20 and 30 mm outward, side_scale 2.5 (by hand: forward 234, backward 180, sideways 167 mm/s, turning 1.48 rad/s); the start of ers210-trot's search."
front_foot: [0.01065, 0.02]
back_foot: [-0.01443, 0.03]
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
swing_lead: 0.0
front_lead: 0.02253
back_lead: 0.02508
step_limit: reach
step_fraction: 0.27
side_scale: 2.5
