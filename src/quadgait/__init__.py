"""quadgait: design, simulate, tune and drive dynamic gaits for 12-DOF quadruped robots.

The core follows Toyomasu & Shinohara, "Developing dynamic gaits for four legged robots"
(RoboCup 2003): leg kinematics (§3), leg strokes (§4), gait parameters (§5), composite
walking (§6), and a motion engine that computes all twelve joint angles every motion frame.
"""

import os

# Offscreen rendering without a screen: EGL unless the user chose otherwise. MuJoCo reads this
# once, when it is first imported, and any part of quadgait may be the first to import it
# (the simulator, the studio's scene), so it is set here, before any of them.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
