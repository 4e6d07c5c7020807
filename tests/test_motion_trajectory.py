"""Ruckig moves: time-optimal synchronized PTP, exact time scaling, errors."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig
from conftest import assert_close

from energy_sim.exceptions import ParameterError, TrajectoryError
from energy_sim.motion.trajectory import AxisLimits, check_override, plan_ptp

LIMITS = AxisLimits(
    (2.15, 2.0, 1.96, 3.12, 3.0, 3.83), (3.0, 3.0, 3.5, 6.0, 6.0, 8.0), (20, 20, 25, 60, 60, 80)
)


def _random_moves(n, seed=0):
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6), rng.uniform(0.05, 1.0)) for _ in range(n)
    ]


def test_sampler_equals_ruckig_at_time():
    q0, q1, _ = _random_moves(1, seed=3)[0]
    move = plan_ptp(q0, q1, LIMITS)
    inp = ruckig.InputParameter(6)
    inp.current_position, inp.target_position = q0.tolist(), q1.tolist()
    inp.max_velocity, inp.max_acceleration = list(LIMITS.v_max), list(LIMITS.a_max)
    inp.max_jerk = list(LIMITS.j_max)
    traj = ruckig.Trajectory(6)
    ruckig.Ruckig(6).calculate(inp, traj)
    t = np.linspace(0, move.duration_s, 777)
    q, qd, qdd = move.evaluate(t)
    ref = np.array([np.concatenate(traj.at_time(x)) for x in t])
    assert_close(q, ref[:, :6], rtol=0, atol=1e-12, what="q")
    assert_close(qd, ref[:, 6:12], rtol=0, atol=1e-12, what="qd")
    assert_close(qdd, ref[:, 12:], rtol=0, atol=1e-11, what="qdd")


def test_moves_reach_targets_within_limits_and_synchronised():
    for q0, q1, _ in _random_moves(30, seed=1):
        move = plan_ptp(q0, q1, LIMITS)
        t = np.linspace(0, move.duration_s, 2001)
        q, qd, qdd = move.evaluate(t)
        assert_close(q[0], q0, rtol=0, atol=1e-12, what="start")
        assert_close(q[-1], q1, rtol=0, atol=1e-9, what="target")
        assert_close(qd[[0, -1]], 0.0, rtol=0, atol=1e-9, what="rest to rest")
        assert np.all(np.abs(qd) <= np.asarray(LIMITS.v_max) * (1 + 1e-9))
        assert np.all(np.abs(qdd) <= np.asarray(LIMITS.a_max) * (1 + 1e-9))
        # synchronized: every axis moves until the end
        moving = np.abs(qd[-50:-1]) > 0
        assert np.all(moving[:, np.abs(q1 - q0) > 1e-3].any(axis=0))


def test_override_is_exact_time_scaling():
    """q_β(t) = q_O(βt), q̇_β = β q̇_O(βt), q̈_β = β² q̈_O(βt) to 1e-9 (Meike (1), (36))."""
    worst = 0.0
    for q0, q1, beta in _random_moves(100, seed=2):
        ref = plan_ptp(q0, q1, LIMITS)
        scaled = plan_ptp(q0, q1, LIMITS, beta)
        assert scaled.duration_s == pytest.approx(ref.duration_s / beta, rel=1e-12)
        t = np.linspace(0, scaled.duration_s, 501)
        q, qd, qdd = scaled.evaluate(t)
        qo, qdo, qddo = ref.evaluate(beta * t)
        worst = max(
            worst,
            *(np.abs(a - b).max() for a, b in ((q, qo), (qd, beta * qdo), (qdd, beta**2 * qddo))),
        )
    assert worst < 1e-9, worst


@pytest.mark.parametrize("beta", [0.0, -0.5, 1.0001, float("nan"), "fast"])
def test_override_outside_0_1_is_rejected(beta):
    with pytest.raises(
        ParameterError, match=r"override ratio must be in \[0.001, 1\] \(in \(0, 1\]\)"
    ):
        plan_ptp(np.zeros(6), np.ones(6), LIMITS, beta, name="m1")
    with pytest.raises(ParameterError, match="beta"):
        check_override(beta, "beta")


def test_ruckig_failure_names_the_move():
    with pytest.raises(TrajectoryError, match="move 'to weld 3': start/target need 6 values"):
        plan_ptp(np.zeros(5), np.ones(6), LIMITS, name="to weld 3")
    with pytest.raises(TrajectoryError, match="move 'x': start and target must be finite"):
        plan_ptp(np.zeros(6), np.full(6, np.inf), LIMITS, name="x")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"v_max": (1.0, -1.0), "a_max": (1, 1), "j_max": (1, 1)}, "v_max = [1.0, -1.0]"),
        ({"v_max": (1.0, 1.0), "a_max": (1,), "j_max": (1, 1)}, "a_max = [1.0]: needs one value"),
    ],
)
def test_bad_limits(kwargs, message):
    with pytest.raises(ParameterError) as err:
        AxisLimits(**kwargs)
    assert message in str(err.value)
