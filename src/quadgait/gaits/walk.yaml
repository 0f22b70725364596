# quadgait gait: walk
# Lateral-sequence walk: fl, rr, fr, rl a quarter period apart; three paws on the floor (β = 0.75).
name: walk
description: Statically stable walk, three paws always on the floor.
front_foot: [-0.005, 0.012]
back_foot: [-0.015, 0.012]
front_height: 0.110
back_height: 0.125
power_ratio: 0.75
diagonal_phase: 0.25
left_right_phase: 0.5
period: 1.00
stroke: hermite
front_lift: 0.012
back_lift: 0.012
