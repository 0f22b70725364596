# quadgait gait: pace
# Lateral pairs in phase (fl with rl, fr with rr), left and right half a period apart (Fig. 3).
name: pace
description: Pace, the two legs of each side together; sways the body from side to side.
front_foot: [-0.005, 0.012]
back_foot: [-0.015, 0.012]
front_height: 0.110
back_height: 0.125
power_ratio: 0.5
diagonal_phase: 0.5
left_right_phase: 0.5
period: 0.50
stroke: hermite
front_lift: 0.010
back_lift: 0.010
