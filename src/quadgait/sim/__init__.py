"""The simulated robot: a MuJoCo model built from a robot description, its servos, runs and
measurements.

* `quadgait.sim.model` — the MuJoCo model, built with `mujoco.MjSpec` from the robot file.
* `quadgait.sim.run` — walking the model with the motion engine, and what is measured.
"""

import os

# Offscreen rendering without a screen: EGL unless the user chose otherwise. MuJoCo reads this
# when it is first imported, so it is set here, before any submodule imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
