# Unitree Go1, as quadgait models it.
# Sources:
#   [xacro]     unitreerobotics/unitree_ros, robots/go1_description/xacro/const.xacro
#               (the version with motor-rotor links, commit ca57a1857c7e; leg.xacro at the same commit)
#   [urdf]      unitreerobotics/unitree_ros, robots/go1_description/urdf/go1.urdf
#               (generated from the xacro; same figures, commit 4590b76ec8fb)
#   [menagerie] google-deepmind/mujoco_menagerie, unitree_go1/go1.xml (derived from the URDF above;
#               its joint ranges and torque limits agree with it)
#   [sdk]       unitreerobotics/unitree_legged_sdk, example/example_position.cpp (Go1 low level)
#   [guide]     unitree_guide, Unitree's example controller: unitreerobotics/unitree_guide
#               src/main.cpp; src/common/unitreeRobot.cpp and src/FSM/State_Trotting.cpp as read
#               in its forks (e.g. fan-ziqi/unitree_guide)
#   [estimate]  our estimate where no primary source publishes the figure; reasoning given
# Older versions of const.xacro/go1.urdf in unitree_ros carry other limits (hip ±46° or ±60°,
# 33.5 N·m, 21 rad/s; trunk 4.8 kg). We follow the current version, which Menagerie also uses.
# Units: metres, radians, seconds, kilograms, newton-metres.
name: go1
# The gait the robot starts with: the shipped Go1 gait that walks every direction honestly at
# its largest command (issue 19, measured on uneven floors laid to the end of each run;
# docs/performance.md "The Go1 on floors that reach"). `go1-fast` is faster forward only.
default_gait: go1-trot
title: Unitree Go1
# [urdf] FL_hip_joint about x (abduction), FL_thigh_joint about y, FL_calf_joint about y.
chain: abductor-hip-knee
motion_frame: 0.002        # [sdk] low-level loop dt = 0.002 s (500 Hz; the SDK allows 0.001–0.01)
paw_radius: 0.02           # [xacro] foot_radius 0.02 ([urdf] foot collision sphere; Menagerie uses 0.023)
# [estimate] rubber foot on a hard floor: between the 0.6 of the [urdf] Gazebo foot tags (mu1/mu2)
# and the 0.8 of the [menagerie] foot geoms; floor friction is a run parameter.
paw_friction: 0.7

body:
  size: [0.3762, 0.0935, 0.114]    # [xacro] trunk_length, trunk_width, trunk_height (collision box)
  # [xacro] trunk_mass 5.204. The four hip-motor rotor links fixed to the trunk (0.089 kg each)
  # are left out: the URDF says the rotor links only show where the rotors are.
  mass: 5.204
  head_mass: 0.0                   # no separate head link: the head is part of the trunk
  head_position: [0.0, 0.0, 0.0]

# Gait posture ranges [estimate]: no Unitree source states them; reasoning from the figures here
# and from [guide].
#   height: highest 0.38 m: with the paw straight below the hip and the calf at its upper limit
#     (−0.888 rad) the hip-to-paw distance is 0.426 × cos(0.444) = 0.385 m, + paw radius = 0.405 m;
#     0.38 leaves room to stride. Lowest 0.15 m keeps the trunk box (half height 0.057) and the hip
#     cylinders (radius 0.046 [xacro]) clear of the floor. [guide] stands with the feet 0.32 m below
#     the hip axes (0.34 m shoulder height); [menagerie]'s home pose has the trunk at 0.27 m.
#   lift: up to 0.11 m, the paper's 35 mm lift on the AIBO's ≈ 137 mm leg (≈ 0.26) scaled to
#     l2 + l3 = 0.426 m; [guide] trots with a 0.08 m swing height.
#   period: [guide] trots with a 0.45 s period (0.4 s "running trot", 1.1 s crawl); shortest
#     0.2 s, half the running trot, longest a slow 4 s stroke as for the AIBO.
servo:
  # How the servos are built (quadgait.sim.servo), the same structure as the ERS-210's.
  # kp [estimate] 4.2 per rad of the 23.7 N·m hip stall torque: 100 N·m/rad, the stiffness the
  #   simulated Go1 needs to hold its 12 kg within ~0.05 rad at a trot's 5–10 N·m (at 40 N·m/rad
  #   it sagged 13° nose-down and could not walk; docs/performance.md); Unitree's examples
  #   command position gains of 20–100 N·m/rad.
  # kd [estimate] 0.08 per rad/s (≈ 2 N·m·s/rad at the hip) on the error.
  # latency_frames [estimate] 1: Unitree's low-level commands go over UDP at 500 Hz–1 kHz to
  #   motor drivers that run their own loops; one 8 ms frame of delay covers it.
  # armature: the rotor's reflected inertia through the 6.33:1 gearbox, ≈ 0.01 kg·m² as in
  #   MuJoCo Menagerie's go1.xml.
  kp: 4.2
  kd: 0.08
  latency_frames: 1
  armature: 0.01

gait_limits:
  height: [0.15, 0.38]
  lift: [0.0, 0.11]
  period: [0.2, 4.0]

# Limb figures shared by the legs (YAML anchors); each leg lists its own position and joints.
# [xacro] leg_offset_x 0.1881, leg_offset_y 0.04675: the hip (abduction) joint axes, trunk frame.
# [xacro] thigh_offset 0.08 (hip to thigh joint, along y), thigh_length 0.213, calf_length 0.213
#         (calf joint to foot centre).
# Masses: upper = hip link 0.591 + thigh link 0.92 = 1.511 (the hip link rides with the thigh
#   here); lower = calf 0.135862 + foot 0.06 = 0.195862 [xacro]. The thigh- and calf-motor rotor
#   links (0.089 kg each) are left out, as for the trunk; [menagerie] folds them in instead
#   (hip 0.68, thigh 1.009, calf 0.195862). Total here 12.03 kg.
# Joint limits [xacro] (hip_/thigh_/calf_position_min/max, velocity_max, torque_max):
#   abduction ±0.863 rad, 30.1 rad/s, 23.7 N·m. Unitree's sign is mirrored for the right legs
#     (leg.xacro); quadgait's positive abduction is outward on both sides, and the range is
#     symmetric, so it is the same for all legs.
#   thigh −0.686…4.501 rad, 30.1 rad/s, 23.7 N·m (all legs alike; positive swings the foot back).
#   calf −2.818…−0.888 rad, 20.06 rad/s, 35.55 N·m (always negative: knee branch −1).
# No-load speed [estimate]: not published in these sources. The URDF velocity limit is already
#   the actuator's top output speed, so the no-load speed is taken a little (≈6%) above it:
#   32 rad/s for abduction and thigh, and 32 / 1.5 = 21.3 rad/s for the calf, whose limits
#   (35.55 = 1.5 × 23.7 N·m, 20.06 = 30.1 / 1.5 rad/s) show an extra 1.5:1 reduction.
x-leg: &leg {l1: 0.08, l2: 0.213, l3: 0.213, knee: -1, mirror_x: false, upper_mass: 1.511, lower_mass: 0.195862}
x-abductor: &abductor {lower: -0.863, upper: 0.863, max_speed: 30.1, max_torque: 23.7, no_load_speed: 32.0}
x-hip: &hip {lower: -0.686, upper: 4.501, max_speed: 30.1, max_torque: 23.7, no_load_speed: 32.0}
x-knee: &knee {lower: -2.818, upper: -0.888, max_speed: 20.06, max_torque: 35.55, no_load_speed: 21.3}

legs:
  fl:
    <<: *leg
    shoulder: [0.1881, 0.04675, 0.0]
    joints:
      - {name: fl_abductor, <<: *abductor}
      - {name: fl_hip, <<: *hip}
      - {name: fl_knee, <<: *knee}
  fr:
    <<: *leg
    shoulder: [0.1881, -0.04675, 0.0]
    joints:
      - {name: fr_abductor, <<: *abductor}
      - {name: fr_hip, <<: *hip}
      - {name: fr_knee, <<: *knee}
  rl:
    <<: *leg
    shoulder: [-0.1881, 0.04675, 0.0]
    joints:
      - {name: rl_abductor, <<: *abductor}
      - {name: rl_hip, <<: *hip}
      - {name: rl_knee, <<: *knee}
  rr:
    <<: *leg
    shoulder: [-0.1881, -0.04675, 0.0]
    joints:
      - {name: rr_abductor, <<: *abductor}
      - {name: rr_hip, <<: *hip}
      - {name: rr_knee, <<: *knee}
