# quadgait gait: gallop
# Transverse gallop: rl, rr, fl, fr in quick succession, short stance (β = 0.3) and a flight
# phase. The paper (§5) found galloping infeasible on the ERS-210 for lack of motor power.
# The low 6 mm lift lets its swing pass the joint speed limits at all; `quadgait walk --gait
# gallop --max forward --robust` then shows what the simulated motors make of it.
name: gallop
description: Transverse gallop with flight phases; beyond the ERS-210's motors (paper §5).
front_foot: [-0.005, 0.012]
back_foot: [-0.015, 0.012]
front_height: 0.110
back_height: 0.125
power_ratio: 0.3
diagonal_phase: 0.6
left_right_phase: 0.1
period: 0.30
stroke: half_ellipse
front_lift: 0.006
back_lift: 0.006
