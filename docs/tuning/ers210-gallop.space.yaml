# quadgait search space: ers210, gallops
# The shipped ERS-210 space with the legs' phases of the paper's transverse gallop (the `gallop`
# preset: α 0.1, φ 0.6) in place of the trot's: the issue-19 check that the tuner finds no honest
# gallop faster than the best trot (the paper: gallops need more power than the motors have).
# `quadgait tune --space docs/tuning/ers210-gallop.space.yaml --start gallop ...` Every bound
# lies inside the paper's ranges (§5: FH, BH 50–150 mm; FrontZ, BackZ 0–35 mm; β, φ, α in 0–1)
# and the robot file's gait limits; the fields not listed come from the start gait.
robot: ers210
description: Transverse gallops with the speed swing (trapezoid), step limited by reach.
fixed:
  stroke: trapezoid        # rises early and fast, so that a lagging paw leaves the floor
  step_limit: reach        # the paper's maximum step; the engine's rate limit shapes the path
  left_right_phase: 0.1    # the transverse gallop's (the `gallop` preset's)
  diagonal_phase: 0.6
parameters:
  front_height: [0.065, 0.150]     # FH, m: down to the crouch of published fast walks (70–77)
  back_height: [0.080, 0.150]      # BH, m (published fast walks: 108–112)
  front_foot.x: [-0.030, 0.050]    # stroke centres relative to the shoulder, m
  front_foot.y: [-0.010, 0.040]
  back_foot.x: [-0.030, 0.050]
  back_foot.y: [-0.010, 0.040]
  power_ratio: [0.30, 0.70]        # β
  period: {low: 0.16, high: 0.60, log: true}   # s
  front_lift: [0.003, 0.035]       # FrontZ, m
  back_lift: [0.003, 0.035]        # BackZ, m
  swing_rise: [0.05, 0.50]
  swing_fall: [0.05, 0.50]
  swing_lead: [0.0, 0.50]
  front_lead: [0.0, 0.06]          # s: targets ahead of the clock, for the servos' lag
  back_lead: [0.0, 0.06]
  step_fraction: [0.10, 0.90]      # share of the reach-limited step the gait uses
  side_scale: [0.5, 4.0]           # ... sideways, as a share of step_fraction's
  turn_scale: [0.8, 3.0]           # ... turning, as a multiple of the translation's share
constraints:
  # no limit on swing contact: a speed counts when it holds on the uneven floors of the robust
  # set (quadgait.sim.conditions), where a dragging paw catches on the ridges
  swing_contact: 1.0
  tilt: 12                 # degrees of roll or pitch: a margin under the 15° a result may
                           # have; the fastest trots pitch ~9° and nose-dive when the centre
                           # of mass sits 3-4 mm further forward
