# quadgait gait: go1-trot
# A trot for the Unitree Go1's posture: shoulders 0.30 m above the floor (Unitree's own stance is
# about 0.3 m), paws under the thighs (0.08 m outboard, the hip offset), 6 cm lift, 0.4 s period (unitree_guide trots at 0.45 s).
name: go1-trot
description: Trot for the Unitree Go1, diagonal pairs together.
front_foot: [0.0, 0.08]
back_foot: [0.0, 0.08]
front_height: 0.300
back_height: 0.300
power_ratio: 0.5
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.40
stroke: bezier
front_lift: 0.060
back_lift: 0.060
