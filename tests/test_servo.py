"""The simulated servo as it is built: a DC motor behind a digital PD on the error, fed through
the command pipeline (`quadgait.sim.servo`), checked against the closed forms of its response."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from quadgait import robots
from quadgait.robots import Joint, Servo
from quadgait.sim import servo
from quadgait.sim.model import Variation, compile_model

INERTIA = 2e-3
"""kg·m² about the hinge: all of it the rotor's armature (the link has next to no mass)."""
JOINT = Joint(name="test", lower=-3.0, upper=3.0, max_speed=2.8, max_torque=0.5, no_load_speed=4.0)


def one_joint(figures: Servo, torque: float, timestep: float = 1e-4) -> mujoco.MjModel:
    """A single hinge in zero gravity with `INERTIA`, driven by a servo built as the robots'."""
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep
    spec.option.gravity = [0, 0, 0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    body = spec.worldbody.add_body(name="link", mass=1e-6, inertia=[1e-9, 1e-9, 1e-9])
    hinge = body.add_joint(
        name="test", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], armature=INERTIA
    )
    servo.add_servo(spec, hinge, JOINT, figures, torque)
    servo.add_back_emf(spec, JOINT, torque, JOINT.no_load_speed)
    return spec.compile()


FIGURES = Servo(kp=20.0, kd=0.01, latency_frames=0, armature=INERTIA)


def test_a_small_step_follows_the_closed_form_of_a_damped_second_order_response():
    """Unsaturated (a 0.02 rad step: 40% of full drive), J·q̈ = τs·kp·e − τs·(kd + 1/ω0)·q̇."""
    torque = 0.5
    model = one_joint(FIGURES, torque)
    data = mujoco.MjData(model)
    step = 0.02
    data.ctrl[0] = step
    stiffness = torque * FIGURES.kp
    damping = torque * (FIGURES.kd + 1 / JOINT.no_load_speed)
    natural = math.sqrt(stiffness / INERTIA)
    ratio = damping / (2 * math.sqrt(stiffness * INERTIA))
    assert 0.3 < ratio < 1.0  # underdamped, as the ERS-210's figures make it
    damped = natural * math.sqrt(1 - ratio**2)
    times, angles = [], []
    for _ in range(3000):  # 0.3 s
        mujoco.mj_step(model, data)
        times.append(data.time)
        angles.append(data.qpos[0])
    t = np.array(times)
    expected = step * (
        1
        - np.exp(-ratio * natural * t)
        * (np.cos(damped * t) + ratio * natural / damped * np.sin(damped * t))
    )
    np.testing.assert_allclose(angles, expected, atol=0.01 * step)


@pytest.mark.parametrize("torque", [0.25, 0.5, 2.0])
def test_a_ramp_is_followed_with_the_lag_of_the_back_emf_alone_whatever_the_motor(torque):
    """Through the pipeline (latency 0), a target moving at ω is followed ω/(ω0·kp) behind:
    the D term acts on the error, and the gains are shares, so the stall torque does not
    change the lag (the old servo lagged (kv + τs/ω0)/kp, more for a stronger motor)."""
    frame, speed = 0.008, 1.5
    model = one_joint(FIGURES, torque)
    data = mujoco.MjData(model)
    pipeline = servo.Pipeline([0], [FIGURES.kd / FIGURES.kp], frame)
    pipeline.stand([0], np.zeros((1, 12)))
    steps = round(frame / model.opt.timestep)
    lags = []
    for index in range(1, 100):
        target = speed * index * frame
        pipeline.push(np.full((1, 12), target))
        for substep in range(steps):  # the target moves through the frame, as in the robot
            data.ctrl[0] = pipeline.controls([0], (substep + 1) / steps)[0, 0]
            mujoco.mj_step(model, data)
        lags.append(target - data.qpos[0])  # at the frame's end, where the target is reached
    expected = speed / (JOINT.no_load_speed * FIGURES.kp)
    assert np.mean(lags[-20:]) == pytest.approx(expected, rel=0.05)


def test_latency_delays_the_servos_target_by_whole_frames():
    frame = 0.008
    pipeline = servo.Pipeline([0, 2], [0.0, 0.0], frame)
    pipeline.stand([0, 1], np.zeros((2, 12)))
    seen = []
    for k in range(1, 6):
        pipeline.push(np.full((2, 12), float(k)))
        seen.append(pipeline.controls(slice(None), 1.0)[:, 0])  # where the frame ends
    np.testing.assert_array_equal([row[0] for row in seen], [1, 2, 3, 4, 5])
    np.testing.assert_array_equal([row[1] for row in seen], [0, 0, 1, 2, 3])


def test_the_target_speed_moves_the_control_by_kd_over_kp():
    frame, lead = 0.008, 0.0005
    pipeline = servo.Pipeline([0], [lead], frame)
    pipeline.stand([0], np.zeros((1, 12)))
    pipeline.push(np.full((1, 12), 0.01))
    pipeline.push(np.full((1, 12), 0.03))
    np.testing.assert_allclose(pipeline.controls([0], 1.0), 0.03 + lead * 0.02 / frame)
    # halfway through the frame the target is halfway from the last frame's
    np.testing.assert_allclose(pipeline.controls([0], 0.5), 0.02 + lead * 0.02 / frame)


def test_the_robot_files_servos_build_the_model_with_gains_as_shares_of_the_stall_torque():
    ers210 = robots.load("ers210")
    for strength in (1.0, 2.0):
        model = compile_model(ers210, Variation(strength=strength, gains=(0.7, 1.3)))
        actuator = model.actuator("fl_rotator")
        torque = ers210.legs["fl"].joints[0].max_torque * strength
        assert actuator.gainprm[0] == pytest.approx(torque * ers210.servo.kp * 0.7)
        kp, kd = ers210.servo.kp * 0.7, ers210.servo.kd * 1.3
        np.testing.assert_allclose(actuator.biasprm[:3], [0, -torque * kp, -torque * kd])
        np.testing.assert_allclose(actuator.forcerange, [-torque, torque])


@pytest.mark.parametrize(
    ("variation", "field"),
    [(Variation(gains=(0.0, 1.0)), "gains"), (Variation(latency=-1), "latency")],
)
def test_a_bad_servo_variation_is_refused_naming_the_field(variation, field):
    with pytest.raises(ValueError, match=field):
        compile_model(robots.load("ers210"), variation)
