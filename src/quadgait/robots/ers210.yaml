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
  # How the servos are built (quadgait.sim.servo): a DC motor behind a digital PD on the error,
  # gains as shares of full drive, so that the stall torque sets torque, not lag.
  # [tekkotsu] OPEN-R runs a PID per joint on the error (ERS210Info.h's default leg gains, e.g.
  #   rotator P/I/D 0x16/0x04/0x08 with shifts 0x0E/0x02/0x0F); the gains' units (encoder
  #   counts, control ticks) are not published, so their scale is an [estimate]:
  # kp [estimate] 20 per rad: full drive at 0.05 rad (2.9°) of error, stiff as the ERS-210's
  #   position servos feel held by hand; bracket 10–40 (robust runs vary it ±30%). The lag
  #   while following a moving target is 1/(kp·ω0) = 8.3 ms at ω0 = 6 rad/s.
  # kd [estimate] 0.01 per rad/s: OPEN-R's D gain shifted one more bit than P's (0x0F against
  #   0x0E) makes D small beside P; the back-EMF (τs/ω0) already damps the joint well (damping
  #   ratio ≈ 0.7 with the armature below).
  # latency_frames [estimate] 4: OPEN-R takes joint commands in buffers of four 8 ms frames,
  #   double-buffered [tekkotsu], so a frame computed now is played about one buffer later;
  #   bracket 1–8 frames (robust runs vary it ±1).
  # armature [estimate] a small geared rotor's reflected inertia.
  kp: 20.0
  kd: 0.01
  latency_frames: 4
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
# Servo torque and speed [estimate]: Sony publishes neither. The figures are chosen inside what
#   the real robot's record allows (docs/servo.md: the reasoning; docs/performance.md: the
#   sensitivity):
#   - a floor: the seed's trot walked 224 mm/s with its joints near Sony's recommended 2.8 rad/s
#     while each stance leg carried half of the 1.5 kg body. With the paw 3–6 cm from the
#     shoulder and knee axes that is 0.2–0.45 N·m static, about twice that at a trot's impacts.
#     A DC motor delivers τs·(1 − ω/ω0) at speed ω, so at 2.8 rad/s it must still give ≈ 0.5
#     N·m: τs ≥ 0.5 / (1 − 2.8/ω0). (The previous estimate, 0.5 N·m at ω0 = 4 rad/s, gave
#     0.15 N·m at the recommended speed, and every gait's servos saturated: no honest gait
#     reached the paper's speeds on it.)
#   - a ceiling: the seed found galloping "infeasible due to the lack of powers of motors
#     relative to the weight of the body"; a gallop lands on one or two legs at 2–3 body
#     weights, ≈ 1.5–2.5 N·m at a joint, so τs stays below ≈ 1.5 N·m. Webots' ERS-7 model sets
#     5.45 N·m: a simulator's ceiling, not a measurement.
#   - the recommended speeds are ~45–60% of no-load, as for small geared DC servos.
#   Chosen: stall 1.0 N·m, no-load 6.0 rad/s (0.53 N·m left at 2.8 rad/s). Bracket: stall
#   0.7–1.4 N·m, no-load 4.5–8 rad/s; docs/performance.md gives the shipped speeds at its ends.
x-upper: &upper {l1: 0.0128, l2: 0.064, upper_mass: 0.06}   # [estimate] masses: 0.1 kg a leg
x-rotator: &rotator {lower: -2.0420, upper: 2.0420, max_speed: 2.814, max_torque: 1.0, no_load_speed: 6.0}
x-abductor: &abductor {lower: -0.1920, upper: 1.5533, max_speed: 2.498, max_torque: 1.0, no_load_speed: 6.0}
x-knee: &knee {lower: -0.4712, upper: 2.5656, max_speed: 2.836, max_torque: 1.0, no_load_speed: 6.0}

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
