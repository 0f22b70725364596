"""quadgait: design, simulate, tune and drive dynamic gaits for 12-DOF quadruped robots.

The core follows Toyomasu & Shinohara, "Developing dynamic gaits for four legged robots"
(RoboCup 2003): leg kinematics (§3), leg strokes (§4), gait parameters (§5), composite
walking (§6), and a motion engine that computes all twelve joint angles every motion frame.
"""

__version__ = "0.1.0"
