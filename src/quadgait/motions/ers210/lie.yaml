# quadgait motion: lie (docs/motions.md)
# Body centre 37.5 mm up: the belly on the floor, paws 2 mm above the belly's plane.
name: lie
description: Lie down on the belly, front paws forward, rear paws back (a sphinx).
robot: ers210
interpolation: minimum_jerk
poses:
- time: 1.55
  paws:
    fl: [0.12, 0.085, -0.022]
    fr: [0.12, -0.085, -0.022]
    rl: [-0.12, 0.075, -0.022]
    rr: [-0.12, -0.075, -0.022]
