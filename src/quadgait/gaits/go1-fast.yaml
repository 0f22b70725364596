# quadgait gait: go1-fast
# A fast honest trot for the simulated Unitree Go1 in every direction (issue 19 retune, on
# uneven floors laid to the end of each run: quadgait.sim.floor). Found by `quadgait tune
# --robot go1 --objective omni --start <the previous go1-fast with side_scale 0.4 and turn_scale
# 0.5> --space <the shipped go1 space with side_scale and turn_scale searched in 0.2-1.0>
# --robots 1 --seconds 4 --sigma 0.1 --seed 72 --trials 70 --jobs 2 --batch 4 --finalists 2`
# (trial 28, chosen on 6 fresh robots; 726 s): upright in all 64 verification runs, worst
# forward 1.099 m/s, backward 1.425, sideways 0.503, turning 0.984 rad/s. It walks about
# 0.23 m/s backward beside any step it takes (docs/performance.md, "go1-fast in every
# direction").
name: go1-fast
description: Fast honest trot for the Go1 in every direction (issue 19 model, uneven
  floors), tuned in simulation; drifts backward about 0.23 m/s; see docs/performance.md.
front_foot: [-0.0052, 0.07193]
back_foot: [-0.02537, 0.0595]
front_height: 0.28999
back_height: 0.27601
power_ratio: 0.4353
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.31833
stroke: trapezoid
front_lift: 0.05512
back_lift: 0.04741
swing_rise: 0.40431
swing_fall: 0.20888
swing_lead: 0.02911
front_lead: 0.03191
back_lead: 0.02696
step_limit: joint_speed
step_fraction: 0.46157
side_scale: 0.4716
turn_scale: 0.40498
