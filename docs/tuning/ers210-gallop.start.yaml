# quadgait gait: ers210-gallop-start
name: ers210-gallop-start
description: 'ers210-fast''s parameters with the transverse gallop''s phases (α 0.1,
  φ 0.6): the gallop search''s start'
front_foot: [-0.00188, 0.00151]
back_foot: [-0.01894, 0.02792]
front_height: 0.12869
back_height: 0.12888
power_ratio: 0.52179
diagonal_phase: 0.6
left_right_phase: 0.1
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
turn_scale: 1.0
