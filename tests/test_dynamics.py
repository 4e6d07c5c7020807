"""Split inverse dynamics (Meike (4)), friction (7), motor loads (5) and the β identity (37)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import assert_close

from energy_sim.dynamics import (
    FrictionParams,
    InverseDynamics,
    SplitTorques,
    inverse_dynamics_loop,
    motor_loads,
)
from energy_sim.dynamics.loads import at_override, joint_loads
from energy_sim.exceptions import ModelError, ParameterError
from energy_sim.motion.program import Motion
from energy_sim.motion.trajectory import AxisLimits, plan_ptp

ARM = """
<mujoco>
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <site name="anchor" pos="-0.5 0 0.3"/>
    <body name="l1">
      <joint name="j1" axis="0 0 1" armature="3"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.05" mass="20"/>
      <body name="l2" pos="0 0 0.4">
        <joint name="j2" axis="0 1 0" armature="2" range="-2 2"/>
        <geom type="capsule" fromto="0 0 0 0.8 0 0" size="0.04" mass="12"/>
        <site name="crank" pos="-0.2 0 0"/>
        <body name="l3" pos="0.8 0 0">
          <joint name="j3" axis="0 1 0" armature="1"/>
          <geom type="capsule" fromto="0 0 0 0.6 0 0" size="0.03" mass="6"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="spring" stiffness="5000" springlength="0.2">
      <site site="anchor"/><site site="crank"/>
    </spatial>
  </tendon>
</mujoco>
"""


@pytest.fixture(scope="module")
def arm():
    return mujoco.MjModel.from_xml_string(ARM)


def _states(model, n, seed=0):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-1.5, 1.5, (n, model.nq)),
        rng.uniform(-2, 2, (n, model.nv)),
        rng.uniform(-5, 5, (n, model.nv)),
    )


def test_batched_split_equals_mj_inverse(arm):
    q, qd, qdd = _states(arm, 3000)
    fast = InverseDynamics(arm, chunk=1024).split(q, qd, qdd)  # several chunks
    ref = inverse_dynamics_loop(arm, q, qd, qdd)
    scale = np.abs(ref.tau_I + ref.tau_g).max()
    assert_close(fast.tau_I, ref.tau_I, rtol=0, atol=1e-9 * scale, what="tau_I")
    assert_close(fast.tau_g, ref.tau_g, rtol=0, atol=1e-9 * scale, what="tau_g")


def test_tau_g_includes_the_spring_and_is_velocity_free(arm):
    q, qd, qdd = _states(arm, 50)
    ID = InverseDynamics(arm)
    a = ID.split(q, qd, qdd)
    b = ID.split(q, np.zeros_like(qd), np.zeros_like(qdd))
    assert_close(a.tau_g, b.tau_g, rtol=1e-14, what="tau_g independent of q̇, q̈")
    assert_close(b.tau_I, 0.0, rtol=0, atol=1e-9, what="no inertial torque at rest")
    d = mujoco.MjData(arm)
    d.qpos[:] = q[0]
    mujoco.mj_forward(arm, d)
    assert np.abs(d.qfrc_passive).max() > 1.0, "the spring acts"
    gravity_only = d.qfrc_bias.copy()
    assert_close(a.tau_g[0], gravity_only - d.qfrc_passive, rtol=1e-12, what="g(q) + e(q)")


def test_beta_squared_identity_against_recomputation(arm):
    """τ at q_O(βt) from the β = 1 split by arithmetic = direct recomputation (1e-9)."""
    lim = AxisLimits((1.5, 1.2, 2.0), (3.0, 2.5, 4.0), (20.0, 15.0, 30.0))
    q0, q1 = np.array([-1.0, 0.5, -0.3]), np.array([1.2, -0.8, 1.0])
    ref = plan_ptp(q0, q1, lim)
    ID = InverseDynamics(arm)
    fr = FrictionParams((5.0, 4.0, 2.0), (30.0, 20.0, 10.0))
    gear = np.array([120.0, 150.0, 80.0])
    tp = np.linspace(0, ref.duration_s, 400)  # reference instants t'
    qo, qdo, qddo = ref.evaluate(tp)
    split_ref = ID.split(qo, qdo, qddo)
    ref_motion = Motion(tp, qo, qdo, qddo, *([np.zeros(len(tp))] * 4))
    for beta in (1.0, 0.7, 0.31, 0.08):
        motion, loads = at_override(ref_motion, split_ref, fr, beta, 0.0)  # Meike (37)
        assert_close(motion.t, tp / beta, rtol=1e-15, what="t = t'/β")
        fast = motor_loads(loads, motion.qd, gear)
        scaled = plan_ptp(q0, q1, lim, beta)
        q, qd, qdd = scaled.evaluate(tp / beta)
        direct = ID.split(q, qd, qdd)
        tau_m = (direct.tau_I + direct.tau_g + fr.torque(qd)) / gear
        scale = np.abs(tau_m).max()
        assert_close(fast.tau_m, tau_m, rtol=0, atol=1e-9 * scale, what=f"tau_m at beta {beta}")
        assert_close(
            fast.omega_m,
            gear * qd,
            rtol=0,
            atol=1e-9 * np.abs(gear * qd).max() + 1e-15,
            what=f"omega_m at beta {beta}",
        )


def test_friction_and_motor_side():
    fr = FrictionParams((150.0, 120.0), (300.0, 200.0))
    qd = np.array([[0.5, -0.2], [0.0, 0.1]])
    assert_close(fr.torque(qd), [[150 + 150, -120 - 40], [0.0, 120 + 20]], rtol=1e-15, what="(7)")
    split = SplitTorques(np.array([[10.0, 20.0]] * 2), np.array([[100.0, -50.0]] * 2))
    loads = joint_loads(split, qd, fr)
    assert_close(loads.f, fr.torque(qd), rtol=0, what="f")
    ml = motor_loads(loads, qd, np.array([200.0, 100.0]))
    assert_close(
        ml.tau_m[0], [(10 + 100 + 300) / 200, (20 - 50 - 160) / 100], rtol=1e-15, what="5a"
    )
    assert_close(ml.omega_m[0], [100.0, -20.0], rtol=1e-15, what="(5b)")


def test_damping_is_refused():
    damped = mujoco.MjModel.from_xml_string(ARM.replace('armature="3"', 'armature="3" damping="2"'))
    with pytest.raises(ModelError, match="joint or tendon damping"):
        InverseDynamics(damped)


def test_bad_shapes_and_friction(arm):
    with pytest.raises(ParameterError, match=r"need \(N, 3\)"):
        InverseDynamics(arm).split(np.zeros((4, 3)), np.zeros((4, 2)), np.zeros((4, 3)))
    with pytest.raises(
        ParameterError, match=r"K_c_Nm = \[1.0, -1.0\] N m: must be in \[0, 100000\]"
    ):
        FrictionParams((1.0, -1.0), (1.0, 1.0))
