# quadgait gait: go1-trot
# A trot for the Unitree Go1's posture: shoulders 0.30 m above the floor (Unitree's own stance is
# about 0.3 m), paws under the thighs (0.08 m outboard, the hip offset), 6 cm lift, 0.4 s period
# (unitree_guide trots at 0.45 s). Step fraction 0.4 (issue 19): at the whole step its joint
# speeds allow (2.47 m/s commanded) it fell under the robust set; at 0.4 of it (0.99 m/s, 0.74
# m/s sideways, 3.4 rad/s turning) it stays upright in every direction and condition of the
# robust set and makes 80% or more of its command (docs/performance.md, "The Go1 on floors that
# reach"). The Go1's default: the one Go1 gait that walks every direction.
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
step_fraction: 0.4
