# quadgait gait: bound
# Front pair together, rear pair together, half a period apart; with β = 0.5 two paws are always
# down, so no flight phase is needed.
name: bound
description: Bound without flight, front and rear pairs alternating; pitches the body.
front_foot: [-0.005, 0.012]
back_foot: [-0.015, 0.012]
front_height: 0.110
back_height: 0.125
power_ratio: 0.5
diagonal_phase: 0.5
left_right_phase: 0.0
period: 0.50
stroke: half_ellipse
front_lift: 0.010
back_lift: 0.010
