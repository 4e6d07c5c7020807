"""One KR 210 run forward under servo control, cross-validated against the inverse mode."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from conftest import assert_close

from energy_sim.dynamics.servo import ServoParams
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import ProgramSpec
from energy_sim.motion.trajectory import AxisLimits
from energy_sim.robot.forward import ForwardSettings, run_program_forward
from energy_sim.robot.kr210 import KR210_LIMITS, PayloadParams, build_kr210_model
from energy_sim.robot.model import RobotModel
from energy_sim.robot.params import BrakeSettings, RobotParams
from energy_sim.robot.pipeline import run_program

POSES = {
    "home": [0, -90, 90, 0, 0, 0],
    "p1": [-35, -62, 118, 10, -56, 20],
    "p2": [25, -70, 105, -10, -40, 0],
}
SHORT = ProgramSpec.from_dict(
    {
        "poses_deg": POSES,
        "steps": [
            {"type": "ptp", "to": "p1"},
            {"type": "standstill", "duration_s": 0.6},
            {"type": "ptp", "to": "p2"},
            {"type": "standstill", "duration_s": 0.4, "kind": "wait"},
            {"type": "home"},
        ],
    }
)
PART = {"mass_kg": 90.0, "com_m": [0.05, 0.0, 0.35], "inertia_kg_m2": [3.0, 4.0, 2.5]}
GRIPPER = {"mass_kg": 40.0, "com_m": [0.0, 0.0, 0.15], "inertia_kg_m2": [0.6, 0.6, 0.4]}
PICK_PLACE = ProgramSpec.from_dict(
    {
        "poses_deg": POSES,
        "steps": [
            {"type": "ptp", "to": "p1"},
            {"type": "standstill", "duration_s": 0.6},
            {"type": "payload", **PART},  # picked: gripper + part from here on
            {"type": "ptp", "to": "p2"},
            {"type": "standstill", "duration_s": 0.8},
            {"type": "payload", **GRIPPER},  # placed
            {"type": "home"},
        ],
    }
)
GRIPPER_PARAMS = PayloadParams(**GRIPPER)


@pytest.fixture(scope="module")
def robot():
    return RobotModel(RobotParams(payload=GRIPPER_PARAMS, brakes=BrakeSettings(T_b_s=0.5)))


@pytest.fixture(scope="module")
def coupled(robot):
    return run_program_forward(robot, SHORT, 1e-3, hold_until_s=8.0)


def test_cross_validation_against_the_inverse_mode(robot, coupled):
    """Meike (11) <= 3 % per axis and energy within 1 % (the issue's bounds); here far inside."""
    tr = coupled.tracking
    assert np.all(tr.torque_deviation_pct <= 0.1), tr.torque_deviation_pct
    inverse = run_program(robot, SHORT, 1e-3, hold_until_s=8.0)
    assert tr.E_inverse_J == inverse.ledger.E_ac_J
    assert abs(tr.energy_deviation_pct) < 0.1, tr.energy_deviation_pct
    assert coupled.ledger.E_ac_J == pytest.approx(inverse.ledger.E_ac_J, rel=2e-4)
    assert np.all(tr.max_error_rad < 1e-5) and np.all(tr.rms_error_rad <= tr.max_error_rad)
    assert np.all(tr.saturation_s == 0.0)


def test_cross_validation_at_a_scaled_home_override(robot):
    run = run_program_forward(robot, SHORT, 1e-3, hold_until_s=8.0, home_override=0.55)
    tr = run.tracking
    assert run.plan.home_override == 0.55
    assert np.all(tr.torque_deviation_pct <= 0.1) and abs(tr.energy_deviation_pct) < 0.1


def test_coupled_and_recorded_loops_give_the_same_energies(robot, coupled):
    recorded = run_program_forward(
        robot, SHORT, 1e-3, hold_until_s=8.0, settings=ForwardSettings(loop="recorded")
    )
    a, b = coupled.ledger, recorded.ledger
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert x == pytest.approx(y, rel=1e-9, abs=1e-9), f.name
    assert np.array_equal(coupled.trace.P_ac, recorded.trace.P_ac)
    assert np.array_equal(coupled.motion.q, recorded.motion.q)


def test_the_chunked_loop_follows_the_coupled_one_through_payload_changes(robot):
    """One model stepped by rollout in chunks (cut at the payload events too), the drive
    over every step of each chunk: the coupled loop's numbers bit for bit."""
    coupled = run_program_forward(robot, PICK_PLACE, 1e-3, hold_until_s=8.0)
    chunked = run_program_forward(
        robot, PICK_PLACE, 1e-3, hold_until_s=8.0, settings=ForwardSettings(loop="chunked")
    )
    assert chunked.tracking.loop == "chunked"
    assert chunked.ledger == coupled.ledger
    assert np.array_equal(chunked.trace.P_ac, coupled.trace.P_ac)
    assert np.array_equal(chunked.motion.q, coupled.motion.q)


def test_stage_records_of_a_forward_run(robot, coupled):
    run = coupled
    N = len(run.trace.t)
    assert run.dynamics == "forward" and len(run.motion.t) == N + 1
    h = run.tracking.timestep_s
    assert h == pytest.approx(8.0 / 8000) and run.trace.dt == h
    assert run.ledger.relative_residual < 1e-9 and np.all(run.trace.P_ac >= 0)
    # Meike (5a) gives back the applied motor torque from the joint loads
    L = run.loads
    assert_close((L.tau_I + L.tau_g + L.f) / robot.gear, run.motor.tau_m, rtol=1e-9, atol=1e-9)
    assert_close(run.motor.omega_m, run.motion.qd * robot.gear, rtol=1e-15, what="(5b)")
    # the signals' timings are the segment table's to within one physics step
    assert run.signal_timings.t_c == pytest.approx(run.timings.t_c, abs=h)
    assert run.signal_timings.t_h == pytest.approx(run.timings.t_h, abs=h)
    # with the brakes closed the drives are off (the drive chain gates the torque)
    off = run.trace.gamma_br == 0
    assert off.sum() > 1000 and np.all(run.trace.tau_m[off] == 0.0)
    assert np.all(run.motor.tau_m[:N][off] != 0.0)  # while the servo still holds in MuJoCo


def test_payload_change_mid_program(robot):
    run = run_program_forward(robot, PICK_PLACE, 1e-3, hold_until_s=8.0)
    inverse = run_program(robot, PICK_PLACE, 1e-3, hold_until_s=8.0)
    p = run.plan
    assert p.payload_changes() == ((p.segments[1].t_end, 1), (p.segments[3].t_end, 2))
    # holding at p2 with the part: gravity of a model built with gripper + part
    with_part = build_kr210_model(PayloadParams(**PART), robot.params.balancer)
    d = mujoco.MjData(with_part)
    d.qpos[:] = np.radians(POSES["p2"])
    mujoco.mj_inverse(with_part, d)
    tau_g = d.qfrc_inverse.copy()
    seg = p.segments[3]  # the standstill at p2, after the settling of the first 0.2 s
    t = run.motion.t[:-1]
    rows = (t > seg.t_start + 0.3) & (t < seg.t_end - 0.05)
    assert rows.sum() > 200
    # up to the friction stiction may carry at rest (here < 1 % of K_c)
    slack = 0.01 * np.asarray(robot.params.friction.K_c_Nm) / robot.gear
    assert np.all(np.abs(run.motor.tau_m[:-1][rows] - tau_g / robot.gear) <= slack)
    inv_rows = (inverse.motion.t > seg.t_start + 0.3) & (inverse.motion.t < seg.t_end - 0.05)
    assert_close(
        inverse.motor.tau_m[inv_rows],
        tau_g / robot.gear,
        rtol=1e-9,
        atol=1e-9,
        what="inverse holding torque with the part",
    )
    # without the pick the same pose needs clearly less A2 torque (the part weighs 90 kg)
    plain = run_program_forward(robot, SHORT, 1e-3, hold_until_s=8.0)
    t_plain = plain.motion.t[:-1]
    stand = (t_plain > plain.plan.segments[3].t_start + 0.3) & (
        t_plain < plain.plan.segments[3].t_end - 0.05
    )
    A2_plain = robot.gear[1] * plain.motor.tau_m[:-1][stand, 1].mean()
    assert abs(tau_g[1] - A2_plain) > 500.0  # [N m] joint side: 90 kg at ~1.5 m
    tr = run.tracking
    assert np.all(tr.torque_deviation_pct <= 0.1) and abs(tr.energy_deviation_pct) < 0.1
    assert np.all(tr.max_error_rad < 1e-5)  # the feed-forward knows the load change


def test_torque_saturates_at_the_motor_peak(robot):
    fast = dataclasses.replace(
        KR210_LIMITS, a_max=(15.0, *KR210_LIMITS.a_max[1:]), j_max=(300.0, *KR210_LIMITS.j_max[1:])
    )
    assert isinstance(fast, AxisLimits)
    strong = RobotModel(dataclasses.replace(robot.params, limits=fast))
    run = run_program_forward(strong, SHORT, 1e-3, hold_until_s=6.0)
    tr = run.tracking
    peak = strong.motor_peak_torque_Nm()
    assert tr.saturation_s[0] > 0.05  # A1 cannot give the acceleration asked for
    assert np.all(np.abs(run.motor.tau_m) <= peak * (1 + 1e-12))
    assert tr.max_error_rad[0] > 1e-3  # it lags behind the reference ...
    assert abs(run.motion.q[-1, 0] - run.plan.home_pose[0]) < 1e-5  # ... and still arrives


def test_an_unstable_servo_loop_is_refused(robot):
    settings = ForwardSettings(servo=ServoParams(bandwidth_hz=100.0))
    with pytest.raises(ParameterError, match=r"servo: the discrete position loop is unstable at"):
        run_program_forward(robot, SHORT, 5e-3, hold_until_s=6.0, settings=settings)
