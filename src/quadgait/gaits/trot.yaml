# quadgait gait: trot
# Diagonal pairs in phase (fl with rr, fr with rl), the pairs half a period apart (paper Fig. 3).
# β = 0.4 < 0.5 gives short flight phases (a semi-dynamic trot) and the swing more time: the
# swing, not the stance, is what the joint speed limits bind first at β = 0.5.
name: trot
description: Semi-dynamic trot, diagonal pairs together; the paper's fastest ERS-210 gait.
front_foot: [-0.005, 0.012]
back_foot: [-0.015, 0.012]
front_height: 0.110
back_height: 0.125
power_ratio: 0.4
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.40
stroke: hermite
front_lift: 0.010
back_lift: 0.010
