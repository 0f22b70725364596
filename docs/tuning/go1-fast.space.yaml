# quadgait search space: go1 (the shipped one with side_scale and turn_scale searched: go1-fast, 2026-12-24)
# What `quadgait tune --robot go1` searches unless --space names another file: trots around
# Unitree's own stance, inside the robot file's gait limits (height 0.15-0.38 m, lift 0-0.11 m,
# period 0.2-4 s). Fields not listed come from the start gait (go1-trot).
robot: go1
description: Go1 trots with the speed swing (trapezoid), step limited by the joint speeds.
fixed:
  stroke: trapezoid
  left_right_phase: 0.5
  diagonal_phase: 0.0
parameters:
  front_height: [0.22, 0.34]
  back_height: [0.22, 0.34]
  front_foot.x: [-0.06, 0.06]
  front_foot.y: [0.05, 0.11]
  back_foot.x: [-0.06, 0.06]
  back_foot.y: [0.05, 0.11]
  power_ratio: [0.35, 0.65]
  period: {low: 0.22, high: 0.60, log: true}
  front_lift: [0.03, 0.10]
  back_lift: [0.03, 0.10]
  swing_rise: [0.05, 0.50]
  swing_fall: [0.05, 0.50]
  swing_lead: [0.0, 0.30]
  front_lead: [0.0, 0.05]
  back_lead: [0.0, 0.05]
  step_fraction: [0.10, 1.0]
  side_scale: [0.2, 1.0]
  turn_scale: [0.2, 1.0]
constraints:
  # no limit on swing contact: a speed counts when it holds on the uneven floors of the robust
  # set (quadgait.sim.conditions), where a dragging paw catches on the ridges
  swing_contact: 1.0
  tilt: 15
