"""The simulated robot: a MuJoCo model built from a robot description, its servos, its body
and runs of it.

* `quadgait.sim.model` — the MuJoCo model, built with `mujoco.MjSpec` from the robot file.
* `quadgait.sim.body` — N simulated robots that stand, step and report their state.
* `quadgait.sim.backend` — one of them as the control loop's `Backend`.
* `quadgait.sim.run` — walks of the model with the motion engine, measured on the body.
* `quadgait.sim.recording`, `quadgait.sim.render` — a run frame by frame, and its pictures.

(`quadgait/__init__.py` chooses EGL for offscreen rendering before MuJoCo is imported.)
"""
