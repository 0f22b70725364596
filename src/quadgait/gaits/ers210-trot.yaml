# quadgait gait: ers210-trot
# Found by bench/search_trot.py (numpy CMA-ES after a random screen of 3000 gaits by their step
# limits; ~1100 candidates simulated, ~40 min on 1 core): each candidate walked at its `--max`
# command forward, backward, sideways (right) and turning (clockwise), each at the 4
# ROBUST_CONDITIONS (physics step 2 / 1 ms x floor friction 0.8 / 1.0), scored by the worst
# measured speed / the paper's figure over the four directions; falls or |roll|, |pitch| > 15°
# scored 0. Robot file and simulator unchanged.
# Measured (quadgait walk --max DIR --robust --seconds 5, worst of the 4 conditions):
#   forward   169 mm/s  (commanded 229; paper 224)   roll/pitch max 1.4°/2.4°
#   backward  167 mm/s  (commanded 229; paper 224)   roll/pitch max 1.2°/3.1°
#   sideways  160 mm/s  (commanded 186; paper 200)   roll/pitch max 1.3°/2.8°
#   turn     1.62 rad/s (commanded 1.95; paper 2.2)  roll/pitch max 1.0°/2.3°
# No falls. What limits it: the servos lag their rate-limited targets (0.5 N·m saturated on the
# rotators and knees, and the torque–speed curve leaves ~0.15 N·m at 2.8 rad/s), so joints swing
# ~80-88% of the target amplitude and the body makes ~75% (forward/backward) to ~85%
# (sideways/turn) of the command; sideways and turning are also capped by the step limits
# (joint speed limits), below the paper's figures. The low lifts (4-5 mm) are what the
# joint speed limits leave for the swing at this period.
name: ers210-trot
description: Semi-dynamic trot tuned in simulation for the ERS-210 (robust to time step and friction).
expected_feasible: {ers210: true}
front_foot: [0.0003, 0.019]
back_foot: [0.0166, 0.0352]
front_height: 0.1177
back_height: 0.1195
power_ratio: 0.468
diagonal_phase: 0.0
left_right_phase: 0.5
period: 0.47
stroke: hermite
front_lift: 0.0036
back_lift: 0.0054
