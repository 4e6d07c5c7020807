"""The servo's reference on the physics grid: grid, feed-forward, load changes."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
from conftest import assert_close

from energy_sim.motion.program import ProgramSpec
from energy_sim.robot.model import RobotModel
from energy_sim.robot.reference import grid, joint_torque, payload_events, program_reference

PROGRAM = ProgramSpec.from_dict(
    {
        "poses_deg": {"home": [0, -90, 90, 0, 0, 0], "p": [-30, -62, 118, 20, -56, 40]},
        "steps": [
            {"type": "ptp", "to": "p"},
            {"type": "standstill", "duration_s": 0.5},
            {"type": "payload", "mass_kg": 80.0, "com_m": [0, 0, 0.3], "inertia_kg_m2": [2, 2, 1]},
            {"type": "home"},
        ],
    }
)


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def test_the_grid_ends_exactly_at_the_duration():
    t, h = grid(10.0, 3e-3)
    assert len(t) == 3335 and h == pytest.approx(10.0 / 3334) and h <= 3e-3
    assert t[-1] == pytest.approx(10.0, abs=1e-12) and np.allclose(np.diff(t), h)
    assert grid(0.0005, 1e-3)[1] == 0.0005  # shorter than one step: one step


def test_rest_samples_need_only_gravity(robot):
    """joint_torque (gravity once per distinct rest pose) equals the full split everywhere."""
    plan = robot.plan(PROGRAM)
    t, _ = grid(plan.duration_s + 0.5, 1e-3)
    m = plan.motion_at(t)
    piece = plan.payload_index(m.segment)
    tau = joint_torque(robot, plan, piece, m.q, m.qd, m.qdd)
    split = robot.split_pieces(plan, piece, m.q, m.qd, m.qdd)
    full = split.tau_I + split.tau_g + robot.params.friction.torque(m.qd)
    assert_close(tau, full, rtol=1e-12, atol=1e-9, what="tau")
    rest = ~np.any(m.qd != 0, axis=1)
    assert rest.sum() > 500


def test_the_feedforward_inverts_the_euler_step(robot):
    """With the robot on the reference, τ_ff gives the next reference position in one step."""
    plan = robot.plan(PROGRAM)
    t, h = grid(plan.duration_s, 1e-3)
    ref = program_reference(robot, plan, t)
    assert np.all(ref.v[0] == 0) and ref.tau_ff.shape == (len(t), 6)
    m = copy.deepcopy(robot.model)  # no friction in the MJCF: apply the rigid-body part
    d = mujoco.MjData(m)
    m.opt.timestep, m.opt.integrator = h, mujoco.mjtIntegrator.mjINT_EULER
    k = 300  # inside the first move
    d.qpos[:], d.qvel[:] = ref.motion.q[k], ref.v[k]
    friction = robot.params.friction.torque(ref.v[k : k + 1])[0]
    d.qfrc_applied[:] = ref.tau_ff[k] - friction
    mujoco.mj_step(m, d)
    assert_close(d.qpos, ref.motion.q[k + 1], rtol=0, atol=1e-12, what="q after one step")
    assert_close(d.qvel, ref.v[k + 1], rtol=0, atol=1e-9, what="v after one step")


def test_payload_events_at_the_first_step_of_each_load(robot):
    plan = robot.plan(PROGRAM)
    t, _ = grid(plan.duration_s, 1e-3)
    ref = program_reference(robot, plan, t)
    events = payload_events(robot, plan, ref.piece, prefix="")
    change = int(np.flatnonzero(ref.piece == 1)[0])
    assert sorted(events) == [0, change] and t[change] >= plan.payload_changes()[0][0]
    assert t[change - 1] < plan.payload_changes()[0][0]
    m = copy.deepcopy(robot.model)
    events[change][0](m)
    tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tool")
    assert m.body_mass[tool] == 80.0
    events[0][0](m)  # step 0 restores the start load
    assert m.body_mass[tool] == robot.params.payload.mass_kg
    assert payload_events(robot, robot.plan(PROGRAM.with_home_override(1.0)), ref.piece * 0) == {}
