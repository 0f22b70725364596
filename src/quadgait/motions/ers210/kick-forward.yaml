# quadgait motion: kick-forward (docs/motions.md)
# Shift the body 20 mm back and right over fr, rl, rr; lift fl, swing it 65 mm forward and
# back; stand again. The times follow the recommended joint speeds (no stretching).
name: kick-forward
description: Kick forward with the front-left paw, standing on the other three.
robot: ers210
interpolation: minimum_jerk
poses:
- time: 0.85
  paws:
    fl: [0.1034, 0.1039, -0.1184]
    fr: [0.1034, -0.0639, -0.1184]
    rl: [-0.024, 0.1121, -0.1295]
    rr: [-0.024, -0.0721, -0.1295]
- time: 1.8
  paws:
    fl: [0.075, 0.085, -0.085]
    fr: [0.1034, -0.0639, -0.1184]
    rl: [-0.024, 0.1121, -0.1295]
    rr: [-0.024, -0.0721, -0.1295]
- time: 2.55
  paws:
    fl: [0.14, 0.085, -0.095]
    fr: [0.1034, -0.0639, -0.1184]
    rl: [-0.024, 0.1121, -0.1295]
    rr: [-0.024, -0.0721, -0.1295]
- time: 3.3
  paws:
    fl: [0.075, 0.085, -0.085]
    fr: [0.1034, -0.0639, -0.1184]
    rl: [-0.024, 0.1121, -0.1295]
    rr: [-0.024, -0.0721, -0.1295]
- time: 4.25
  paws:
    fl: [0.1034, 0.1039, -0.1184]
    fr: [0.1034, -0.0639, -0.1184]
    rl: [-0.024, 0.1121, -0.1295]
    rr: [-0.024, -0.0721, -0.1295]
- time: 5.1
  paws:
    fl: [0.0724, 0.0764, -0.1053]
    fr: [0.0724, -0.0764, -0.1053]
    rl: [-0.0719, 0.0988, -0.1069]
    rr: [-0.0719, -0.0988, -0.1069]
