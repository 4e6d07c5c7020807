"""Servo gains, the affine MuJoCo actuator and the stability of the discrete loop."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from conftest import assert_close

from energy_sim.dynamics.servo import (
    ServoGains,
    ServoParams,
    configure_servo,
    loop_spectral_radius,
    mass_matrix,
    servo_ctrl,
    servo_gains,
)
from energy_sim.exceptions import ModelError, ParameterError

#: One hinge with a motor (gear 10, ±5 N·m at the shaft) and a point mass on a 1 m arm.
PENDULUM = """
<mujoco>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body>
      <joint name="j" type="hinge" axis="0 1 0" armature="0.5"/>
      <inertial pos="1 0 0" mass="2" diaginertia="1e-3 1e-3 1e-3"/>
    </body>
  </worldbody>
  <actuator><motor name="j" joint="j" gear="10" forcelimited="true" forcerange="-5 5"/></actuator>
</mujoco>
"""


def test_gains_from_inertia_and_bandwidth():
    p = ServoParams(bandwidth_hz=8.0, damping_ratio=0.7)
    g = servo_gains([100.0, 4.0], p)
    w = 2 * math.pi * 8.0
    assert_close(g.kp_Nm_per_rad, [100 * w**2, 4 * w**2], rtol=1e-15, what="kp = J w^2")
    assert_close(g.kd_Nm_s_per_rad, [140 * w, 5.6 * w], rtol=1e-15, what="kd = 2 zeta J w")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"bandwidth_hz": 0.0}, "bandwidth_hz = 0.0 Hz: must be in [0.1, 100]"),
        ({"damping_ratio": 9.0}, "damping_ratio = 9.0: must be in [0.1, 5]"),
    ],
)
def test_servo_params_are_checked(kwargs, message):
    with pytest.raises(ParameterError, match=message.replace("[", r"\[").replace("]", r"\]")):
        ServoParams(**kwargs)


def test_affine_actuator_is_feedforward_plus_pd_and_saturates():
    m = mujoco.MjModel.from_xml_string(PENDULUM)
    g = ServoGains(np.array([400.0]), np.array([30.0]))
    configure_servo(m, [0], [0], g, [0.0], [0.0], 1e-3)
    d = mujoco.MjData(m)
    d.qpos[0], d.qvel[0] = 0.3, -0.2
    q_ref, v_ref, ff = 0.31, -0.25, 12.0  # joint side [rad, rad/s, N m]
    d.ctrl[:] = servo_ctrl(np.array([[ff]]), np.array([[q_ref]]), np.array([[v_ref]]), g, [10.0])
    mujoco.mj_forward(m, d)
    joint = ff + 400.0 * (q_ref - 0.3) + 30.0 * (v_ref + 0.2)  # = 14.5 N m
    assert d.actuator_force[0] == pytest.approx(joint / 10.0, rel=1e-12)  # motor shaft torque
    assert d.qfrc_actuator[0] == pytest.approx(joint, rel=1e-12)
    d.ctrl[:] = 1e3  # far beyond the peak: clamped at the motor peak torque
    mujoco.mj_forward(m, d)
    assert d.actuator_force[0] == 5.0
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and m.opt.timestep == 1e-3


def test_configure_refuses_bad_input():
    m = mujoco.MjModel.from_xml_string(PENDULUM)
    g = ServoGains(np.array([1.0]), np.array([1.0]))
    with pytest.raises(ParameterError, match=r"timestep_s = 0.02 s: the physics step must be"):
        configure_servo(m, [0], [0], g, [0.0], [0.0], 0.02)
    with pytest.raises(ParameterError, match="need equal shapes"):
        configure_servo(m, [0], [0], g, [0.0, 1.0], [0.0], 1e-3)
    free = mujoco.MjModel.from_xml_string(PENDULUM.replace('forcelimited="true"', ""))
    free.actuator_forcelimited[0] = 0
    with pytest.raises(ModelError, match="needs a forcerange"):
        configure_servo(free, [0], [0], g, [0.0], [0.0], 1e-3)


def test_one_joint_loop_radius_matches_the_closed_form():
    """1 DOF, no damping: the symplectic Euler loop sits on the unit circle up to ωh = 2."""
    J, kp, h = 2.0, 800.0, 1e-3
    g = ServoGains(np.array([kp]), np.array([0.0]))
    rho = loop_spectral_radius(np.array([[[J]]]), g, [0.0], h)
    assert rho[0] == pytest.approx(1.0, abs=1e-12)  # energy-preserving, neutrally stable
    w_unstable = 2.2 / h  # ω h > 2: a real eigenvalue below -1
    g = ServoGains(np.array([J * w_unstable**2]), np.array([0.0]))
    assert loop_spectral_radius(np.array([[[J]]]), g, [0.0], h)[0] > 1.0
    # damped: λ² − (2 − h²ω² − 2ζωh)·λ + (1 − 2ζωh) = 0, here with viscous friction
    # K_v added to the derivative gain: b = (kd + K_v)/J
    p, K_v = ServoParams(10.0, 0.7), 3.0
    damped = servo_gains([J], p)
    rho = loop_spectral_radius(np.array([[[J]]]), damped, [K_v], h)[0]
    a, b = damped.kp_Nm_per_rad[0] / J, (damped.kd_Nm_s_per_rad[0] + K_v) / J
    roots = np.roots([1.0, -(2.0 - h * h * a - h * b), 1.0 - h * b])
    assert rho == pytest.approx(np.abs(roots).max(), rel=1e-12) and rho < 1


def test_mass_matrix_includes_the_armature():
    m = mujoco.MjModel.from_xml_string(PENDULUM)
    M = mass_matrix(m, [0.7])
    assert M[0, 0] == pytest.approx(0.5 + 2.0 * 1.0 + 1e-3, rel=1e-12)  # armature + m r^2 + I
