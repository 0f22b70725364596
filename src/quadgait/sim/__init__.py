"""The simulated robot: a MuJoCo model built from a robot description, its servos, runs and
measurements.

* `quadgait.sim.model` — the MuJoCo model, built with `mujoco.MjSpec` from the robot file.
* `quadgait.sim.run` — walking the model with the motion engine, and what is measured.
"""
