# Sony AIBO ERS-210, as quadgait models it.
# Sources:
#   [sony]     Sony, "ERS-210 Model Information" (OPEN-R SDK documentation)
#   [tekkotsu] Tekkotsu framework, ERS210Info.h (joint limits, recommended joint speeds)
#   [paper]    Toyomasu & Shinohara, "Developing dynamic gaits for four legged robots", 2003
#   [estimate] our estimate where no primary source publishes the figure; reasoning given
# Units: metres, radians, seconds, kilograms, newton-metres.
name: ers210
title: Sony AIBO ERS-210
# [paper] §3, Fig. 1: rotator θ1 (lateral axis), abductor θ2, knee θ3.
chain: rotator-abductor-knee
motion_frame: 0.008        # [sony] [paper] §3: twelve angles every 8 ms
# The gait `quadgait robot`, the studio and `quadgait walk` start with: the shipped gait that
# walks honestly in all four directions (docs/tuning/ers210-trot.report.md). `trot`, the
# paper's, makes 44 mm/s of a 0.1 m/s command with its swing paws on the floor 40% of the time.
default_gait: ers210-trot
paw_radius: 0.014          # [sony] ball paw, radius ≈ 14 mm
paw_friction: 0.9          # [estimate] rubber ball paw on the RoboCup carpet; floor friction is a run parameter

body:
  size: [0.180, 0.090, 0.075]      # [paper] §1 body length ≈ 18 cm; [estimate] width and height from photos
  mass: 0.90                       # [estimate] 1.5 kg with battery [sony, unverified] less head 0.2 and legs 4 × 0.1
  head_mass: 0.20                  # [estimate] head with camera and three neck servos
  head_position: [0.095, 0.0, 0.065]   # [estimate] the head sits ahead of and above the front shoulders

servo:
  # [estimate] Sony publishes no servo gains. kp saturates the 0.5 N·m torque at 0.04 rad of
  # error, stiff as the ERS-210's position servos feel; kv adds light damping; the armature is a
  # small geared rotor's reflected inertia. The same figures walked in a feasibility model.
  kp: 12.0
  kv: 0.15
  armature: 0.001

gait_limits:
  height: [0.050, 0.150]   # [paper] §5: 50 mm <= FH, BH <= 150 mm
  lift: [0.0, 0.035]       # [paper] §5: 0 mm <= FrontZ, BackZ <= 35 mm
  period: [0.08, 4.0]      # [estimate] 10 motion frames up to a slow 4 s stroke

# Limb figures shared by the legs (YAML anchors); each leg lists its own position and joints.
# [sony] shoulder J1 axes at x = ±59.5 mm (119 mm front to rear) and y = ±59.2 mm (118.4 mm).
# [sony] upper limb 64 mm from the shoulder axis to the knee; the knee sits 12.8 mm outboard of
#        the J1 axis. The paper's model (Fig. 1) puts that offset l1 along the rotator axis.
# [sony] lower limb, knee to paw centre (straight line): front ≈ 68.7 mm, rear ≈ 76.7 mm.
# Joint limits [tekkotsu] (software limits, inside the mechanical ±120°, −14…92°, −30…150°):
#   J1 rotator ±117° = ±2.0420 rad; J2 abductor −11…89° = −0.1920…1.5533 rad;
#   J3 knee −27…147° = −0.4712…2.5656 rad.
# Recommended max joint speeds [tekkotsu]: J1 2.814, J2 2.498, J3 2.836 rad/s.
# Servo torque [estimate]: not published. 0.5 N·m stall: a trotting ERS-210 carries ≈ 0.75 kg on
#   each stance leg; with the paw ≈ 4–6 cm from the knee axis that needs ≈ 0.3–0.45 N·m, and a
#   feasibility model collapsed near 0.3 N·m, so the servos must hold a margin over it.
#   No-load speed 4.0 rad/s [estimate]: a little above the recommended 2.8 rad/s, as for small
#   geared DC servos whose recommended speed is ~70% of no-load. Results are to be shown at ±40%.
x-upper: &upper {l1: 0.0128, l2: 0.064, upper_mass: 0.06}   # [estimate] masses: 0.1 kg a leg
x-rotator: &rotator {lower: -2.0420, upper: 2.0420, max_speed: 2.814, max_torque: 0.5, no_load_speed: 4.0}
x-abductor: &abductor {lower: -0.1920, upper: 1.5533, max_speed: 2.498, max_torque: 0.5, no_load_speed: 4.0}
x-knee: &knee {lower: -0.4712, upper: 2.5656, max_speed: 2.836, max_torque: 0.5, no_load_speed: 4.0}

legs:
  fl:
    <<: *upper
    shoulder: [0.0595, 0.0592, 0.0]
    l3: 0.0687
    lower_mass: 0.04
    knee: 1                # the J3 range allows the positive branch: elbow behind the paw
    joints:
      - {name: fl_rotator, <<: *rotator}
      - {name: fl_abductor, <<: *abductor}
      - {name: fl_knee, <<: *knee}
  fr:
    <<: *upper
    shoulder: [0.0595, -0.0592, 0.0]
    l3: 0.0687
    lower_mass: 0.04
    knee: 1
    joints:
      - {name: fr_rotator, <<: *rotator}
      - {name: fr_abductor, <<: *abductor}
      - {name: fr_knee, <<: *knee}
  rl:
    <<: *upper
    shoulder: [-0.0595, 0.0592, 0.0]
    l3: 0.0767
    lower_mass: 0.04
    knee: 1
    # [estimate] the rear legs are taken as a front-to-back mirror of the front legs (rear knees
    # pointing forward, as photos of the ERS-210 show); the same joint signs then move a rear
    # paw backward. Set mirror_x: false to try rear knees pointing back.
    mirror_x: true
    joints:
      - {name: rl_rotator, <<: *rotator}
      - {name: rl_abductor, <<: *abductor}
      - {name: rl_knee, <<: *knee}
  rr:
    <<: *upper
    shoulder: [-0.0595, -0.0592, 0.0]
    l3: 0.0767
    lower_mass: 0.04
    knee: 1
    mirror_x: true
    joints:
      - {name: rr_rotator, <<: *rotator}
      - {name: rr_abductor, <<: *abductor}
      - {name: rr_knee, <<: *knee}
