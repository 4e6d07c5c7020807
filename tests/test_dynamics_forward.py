"""The forward step loop, its hook, the rollout fast path and the discrete feed-forward."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import assert_close

from energy_sim.dynamics.forward import (
    ForwardLoop,
    add_torque_sensors,
    rollout_record,
    servo_axes,
)
from energy_sim.dynamics.servo import ServoGains, configure_servo, servo_ctrl
from energy_sim.exceptions import ModelError, ParameterError

#: Two planar two-link arms ("a", "b"), motors with gears and force ranges.
ARMS = """
<mujoco>
  <worldbody>
    {arms}
  </worldbody>
  <actuator>{motors}</actuator>
</mujoco>
"""
ARM = """
<body name="{p}l1" pos="{x} 0 0">
  <joint name="{p}A1" type="hinge" axis="0 1 0" armature="0.2"/>
  <inertial pos="0.5 0 0" mass="3" diaginertia="0.1 0.1 0.1"/>
  <body name="{p}l2" pos="1 0 0">
    <joint name="{p}A2" type="hinge" axis="0 1 0" armature="0.1"/>
    <inertial pos="0.4 0 0" mass="{m2}" diaginertia="0.05 0.05 0.05"/>
  </body>
</body>
"""
MOTOR = '<motor name="{p}{j}" joint="{p}{j}" gear="{g}" forcelimited="true" forcerange="-50 50"/>'
H = 1e-3
N = 1500


def two_arms(friction=(2.0, 1.0), scale=1.0):
    arms = ARM.format(p="a/", x=0, m2=2.0) + ARM.format(p="b/", x=3, m2=1.5)
    motors = "".join(
        MOTOR.format(p=p, j=j, g=g) for p in ("a/", "b/") for j, g in (("A1", 20), ("A2", 10))
    )
    spec = mujoco.MjSpec.from_string(ARMS.format(arms=arms, motors=motors))
    add_torque_sensors(spec, [f"{p}{j}" for p in ("a/", "b/") for j in ("A1", "A2")])
    model = spec.compile()
    axes = servo_axes(model, [["a/A1", "a/A2"], ["b/A1", "b/A2"]])
    gains = ServoGains(scale * np.array([400.0, 150.0]), scale * np.array([40.0, 15.0]))
    for r in range(2):
        configure_servo(model, axes.actuator[r], axes.dof[r], gains, friction, (0.5, 0.2), H)
    return model, axes, gains


def reference(t):
    """Smooth rest-to-rest moves of both arms (R, n) = (2, 2)."""
    s = np.clip(t / (N * H * 0.8), 0, 1)
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5  # quintic, rests at both ends
    q = np.stack([0.8 * blend, -0.5 * blend, -0.6 * blend, 0.9 * blend], axis=1)
    return q


def controls(model, axes, gains):
    """ctrl (N + 1, nu) from the exact discrete inverse of each step (mj_inverse)."""
    t = H * np.arange(N + 1)
    q = reference(t)
    v = np.zeros_like(q)
    v[1:] = (q[1:] - q[:-1]) / H
    a = np.zeros_like(q)
    a[:-1] = (v[1:] - v[:-1]) / H
    d = mujoco.MjData(model)
    ff = np.empty_like(q)
    dof = axes.dof.ravel()
    for k in range(N + 1):
        d.qpos[axes.qpos.ravel()], d.qvel[dof], d.qacc[dof] = q[k], v[k], a[k]
        mujoco.mj_inverse(model, d)  # M a + bias − passive (damping) − constraint (friction)
        ff[k] = d.qfrc_inverse[dof]
    ctrl = np.zeros((N + 1, model.nu))
    for r in range(2):
        cols = slice(2 * r, 2 * r + 2)
        ctrl[:, axes.actuator[r]] = servo_ctrl(
            ff[:, cols], q[:, cols], v[:, cols], gains, axes.gear[r]
        )
    return ctrl, q


class Collect:
    """A step hook that keeps copies of what it receives and returns a fixed power."""

    def __init__(self):
        self.t, self.tau, self.omega, self.gamma = [], [], [], []

    def on_step(self, t_s, tau_m_Nm, omega_m_rad_s, gamma_br):
        self.t.append(t_s)
        self.tau.append(tau_m_Nm.copy())
        self.omega.append(omega_m_rad_s.copy())
        self.gamma.append(gamma_br.copy())
        return np.array([1.0, 2.0]) * len(self.t)


def mass_event(mass):
    def edit(m):
        m.body_mass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "b/l2")] = mass
        mujoco.mj_setConst(m, mujoco.MjData(m))

    return edit


def test_the_discrete_feedforward_alone_tracks_the_reference():
    """No feedback, no Coulomb friction: the inverse of each Euler step reproduces q_ref."""
    model, axes, gains = two_arms(friction=(0.0, 0.0), scale=0.0)
    ctrl, q = controls(model, axes, gains)
    rec = ForwardLoop(model, axes, ctrl, q[0].reshape(2, 2)).run()
    assert_close(rec.q.reshape(N + 1, 4), q, rtol=0, atol=1e-9, what="q without feedback")


def test_loop_and_rollout_give_the_same_steps_bit_for_bit():
    model, axes, gains = two_arms()
    ctrl, q = controls(model, axes, gains)
    events = {0: [mass_event(1.5)], 700: [mass_event(4.0)]}  # a payload picked at step 700
    loop = ForwardLoop(model, axes, ctrl, q[0].reshape(2, 2), hook=Collect(), events=events)
    a = loop.run()
    b = rollout_record(model, axes, ctrl, q[0].reshape(2, 2), events=events)
    for name in ("q", "qd", "qdd", "tau_m", "omega_m"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    # the heavier load after step 700 needs more torque on b/A2 at the same pose
    no_pick = rollout_record(model, axes, ctrl, q[0].reshape(2, 2), events={0: [mass_event(1.5)]})
    assert np.array_equal(no_pick.tau_m[:700], a.tau_m[:700])
    assert np.abs(no_pick.tau_m[800:, 1, 1] - a.tau_m[800:, 1, 1]).max() > 0.1


def test_the_hook_gets_every_step_of_all_robots():
    model, axes, gains = two_arms()
    ctrl, q = controls(model, axes, gains)
    gamma = np.ones((N, 2), dtype=np.int8)
    gamma[1200:, 1] = 0
    hook = Collect()
    rec = ForwardLoop(model, axes, ctrl, q[0].reshape(2, 2), hook=hook, gamma_br=gamma).run()
    assert len(hook.t) == N and hook.t[0] == 0.0 and hook.t[-1] == pytest.approx((N - 1) * H)
    assert np.array_equal(np.array(hook.tau), rec.tau_m[:N])
    assert np.array_equal(np.array(hook.omega), rec.omega_m[:N])
    assert np.array_equal(np.array(hook.gamma), gamma.astype(bool))
    assert np.array_equal(rec.P_ac[:, 1], 2.0 * np.arange(1, N + 1))  # what the hook returned
    # ω_m at t_k is the gear times the mean of the staggered step velocities
    v = np.diff(rec.q, axis=0) / H  # v_{k+1} = (q_{k+1} − q_k)/h
    mean = 0.5 * (np.concatenate([np.zeros((1, 2, 2)), v[:-1]]) + v)
    assert_close(rec.omega_m[:N], mean * axes.gear, rtol=1e-9, atol=1e-9, what="omega_m")
    assert np.all(np.abs(rec.tau_m) <= 50.0)


def test_advance_in_chunks_equals_one_run_and_reset_repeats_it():
    model, axes, gains = two_arms()
    ctrl, q = controls(model, axes, gains)
    events = {0: [mass_event(1.5)], 400: [mass_event(3.0)]}
    loop = ForwardLoop(model, axes, ctrl, q[0].reshape(2, 2), events=events)
    with pytest.raises(ParameterError, match="the run is at step 0 of 1500"):
        loop.record()
    whole = loop.run()
    loop.reset()
    assert loop.step_index == 0 and not loop.done
    for _ in range(7):
        loop.advance(250)
    assert loop.done and loop.step_index == N
    again = loop.record()
    assert again.tau_m is not whole.tau_m and np.array_equal(again.tau_m, whole.tau_m)
    assert np.array_equal(again.q, whole.q)
    # a reset restores step 0's model (the load of step 400 is undone)
    fresh = ForwardLoop(model, axes, ctrl, q[0].reshape(2, 2), events=events).run()
    assert np.array_equal(fresh.tau_m, whole.tau_m)


def test_bad_inputs_are_refused():
    model, axes, gains = two_arms()
    ctrl, q = controls(model, axes, gains)
    q0 = q[0].reshape(2, 2)
    with pytest.raises(ParameterError, match=r"ctrl: expected shape \(N \+ 1 >= 2, 4\)"):
        ForwardLoop(model, axes, ctrl[:, :3], q0)
    with pytest.raises(ParameterError, match=r"events at steps \[1500\]: must be in \[0, 1500\)"):
        ForwardLoop(model, axes, ctrl, q0, events={N: [mass_event(1.0)]})
    with pytest.raises(ParameterError, match=r"gamma_br: expected shape \(1500, 2\) of 0/1"):
        ForwardLoop(model, axes, ctrl, q0, gamma_br=np.full((N, 2), 2))
    with pytest.raises(ModelError, match="model has no sensor 'a/A1_tau_m'"):
        servo_axes(
            mujoco.MjModel.from_xml_string(
                ARMS.format(
                    arms=ARM.format(p="a/", x=0, m2=1.0), motors=MOTOR.format(p="a/", j="A1", g=1)
                )
            ),
            [["a/A1"]],
        )


def test_axes_in_any_order_read_the_same_steps():
    """Non-contiguous addresses (robots listed in another order) take the same values."""
    model, axes, gains = two_arms()
    ctrl, q = controls(model, axes, gains)
    swapped = axes._replace(**{f: getattr(axes, f)[::-1] for f in axes._fields})
    a = ForwardLoop(model, axes, ctrl, q[0].reshape(2, 2), hook=Collect()).run()
    b = ForwardLoop(model, swapped, ctrl, q[0].reshape(2, 2)[::-1], hook=Collect()).run()
    assert np.array_equal(a.tau_m, b.tau_m[:, ::-1]) and np.array_equal(a.q, b.q[:, ::-1])


def test_a_diverging_run_is_an_error_not_a_silent_reset(tmp_path, monkeypatch):
    """Gains far beyond the step's stability limit: MuJoCo's warning becomes a ModelError."""
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT in the cwd
    model, axes, gains = two_arms(scale=1e5)
    model.actuator_forcerange[:] = (-1e12, 1e12)  # nothing bounds the force: ω·h >> 2
    ctrl, q = controls(model, axes, gains)
    with pytest.raises(ModelError, match="MuJoCo warned during the forward run"):
        rollout_record(model, axes, ctrl, q[0].reshape(2, 2))
