"""CellRobot.energy (one fused compiled call) equals the stage-by-stage evaluation bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from energy_sim.cell import period as period_module
from energy_sim.cell.period import IDLE_BUS, Cell, CellRobot
from energy_sim.cell.retime import standstill_durations
from energy_sim.drive import kernels
from energy_sim.dynamics.inverse import SplitTorques
from energy_sim.exceptions import ParameterError
from energy_sim.scenario import build_cell, load_scenario


@pytest.fixture(scope="module")
def cell(repo_root):
    return build_cell(load_scenario(repo_root / "scenarios" / "welding_cell.yaml")).cell


def _draws(cell, k, n, seed):
    """(β, T_b): inside and below β_valid, β = 1 and β_min, T_b from 0 to never."""
    rng = np.random.default_rng(seed)
    lo = cell.timing.beta_min[k]
    betas = [1.0, lo, *rng.uniform(lo, 1.0, n).tolist(), *rng.uniform(0.02, 1.0, n).tolist()]
    T_bs = [0.0, 0.1, 1.0, 5.0, 20.0, 30.0, math.inf, *rng.uniform(0.0, 30.0, 3).tolist()]
    return [(b, T_bs[i % len(T_bs)]) for i, b in enumerate(betas)]


@pytest.mark.parametrize("k", [0, 1, 2, 3], ids=["R1", "R2", "R3", "R4"])
def test_fused_period_equals_the_stages_bit_for_bit(cell, k):
    """Every field of PeriodEnergy (parts, ledger, start state, timing) is identical."""
    robot, tm = cell.robots[k], cell.timing
    charged = 0
    for beta, T_b in _draws(cell, k, 40, seed=k):
        fused = robot.energy(beta, T_b, tm)
        assert fused == robot._energy_stages(beta, T_b, tm), (beta, T_b)
        charged += fused.start != IDLE_BUS
    assert charged > 0  # some periods start from a charged bus (the merge ran)


def test_energies_are_the_fused_periods(cell):
    tm, r = cell.timing, cell.robots[2]
    betas = np.linspace(0.05, 1.0, 12).reshape(3, 4)
    E = r.energies(betas, 0.1, tm)
    assert E.shape == (3, 4)
    np.testing.assert_array_equal(E.ravel(), [r.energy(b, 0.1, tm).E_J for b in betas.ravel()])
    assert r.energies(0.5, 5.0, tm).shape == ()


@pytest.mark.parametrize("k", [0, 1, 2, 3], ids=["R1", "R2", "R3", "R4"])
def test_scalar_timing_equals_the_timing_of_the_stages(cell, k):
    """_timing_at (floats) = _parts (brake_durations on arrays), Meike (45), (47)-(50)."""
    robot, tm = cell.robots[k], cell.timing
    timing = robot._cached(tm).timing
    for beta, T_b in _draws(cell, k, 60, seed=10 + k):
        p = robot._parts(beta, T_b, tm)
        got = robot._timing_at(beta, T_b, timing)
        assert got == (p.t_end_prog, p.period_end, p.t_close, p.forbidden), (beta, T_b)
        assert type(got[3]) is bool


def _never_merging(robot):
    """A copy of ``robot`` whose unchanged part regenerates all along (braking at 2 rad/s).

    From a charged bus and from an idle one the DC bus then never reaches the same
    (S, m): the fixed point must iterate whole periods.
    """
    r = robot.with_standstills(standstill_durations(robot.program))
    qd = np.full_like(r._pre_motion.qd, 2.0)
    friction = r._Kc + 2.0 * r._Kv  # at 2 rad/s
    tau_I = np.tile(-friction - 1000.0, (len(qd), 1))  # P_m = τ·q̇ < 0 on every axis
    r._pre_split = SplitTorques(tau_I, np.zeros_like(tau_I))
    r._pre_motion = r._pre_motion._replace(qd=qd)
    return r


def test_fixed_point_iterates_when_the_trajectories_never_meet(cell):
    tm = cell.timing
    r = _never_merging(cell.robots[1])
    fused = r.energy(1.0, 0.1, tm)  # brakes close 0.1 s after arrival: a charged start
    assert fused == r._energy_stages(1.0, 0.1, tm)
    assert fused.start != IDLE_BUS
    a, b = np.zeros(kernels.N_SUMS), np.zeros(kernels.N_SUMS)
    d, avg = r._drive, r._cached(tm).avg
    j, *_ = kernels.sums_merge(
        r._pre_split.tau_I,
        r._pre_split.tau_g,
        r._pre_motion.qd,
        r._pre_dt,
        1.0,
        r._Kc,
        r._Kv,
        r._G,
        d.K,
        avg.I_ph_A,
        d.Q,
        avg.I_dc_A,
        d.P_br,
        d.P_cab,
        d.B,
        *fused.start,
        *IDLE_BUS,
        a,
        b,
    )
    assert j == len(r._pre_dt)  # they never met: the whole period was iterated
    assert a[kernels.S_D] > 0.0  # the unchanged part regenerates into the chopper
    assert abs(fused.ledger.dW_C_J) < 1e-9  # periodic: the bus ends as it starts
    assert abs(fused.ledger.residual_J) < 1e-9 * fused.E_J


def test_no_periodic_state_is_the_same_error(cell, monkeypatch):
    tm = cell.timing
    r = _never_merging(cell.robots[1])
    monkeypatch.setattr(period_module, "MAX_PASSES", 1)
    message = "R2: the DC bus reaches no periodic state in 1 periods at beta = 1.0, T_b = 0.1 s"
    for evaluate in (r.energy, r._energy_stages):
        with pytest.raises(ParameterError) as err:
            evaluate(1.0, 0.1, tm)
        assert str(err.value) == message


@pytest.mark.parametrize("beta", [0.0, -0.1, 1.5, math.nan, math.inf])
def test_bad_override_is_rejected_as_before(cell, beta):
    r, tm = cell.robots[0], cell.timing
    with pytest.raises(ParameterError, match=r"R1 beta = .*: override ratio must be in"):
        r.energy(beta, 5.0, tm)
    with pytest.raises(ParameterError, match=r"T_b_s = -1.0 s: must be >= 0"):
        r.energy(0.5, -1.0, tm)


@pytest.mark.parametrize(("dt_s", "coarse_s"), [(2e-3, None), (1e-3, 1e-3)])
def test_fused_period_on_other_sampling(cell, dt_s, coarse_s):
    """Another move step, standstills at the fine step throughout (None, or coarse = fine)."""
    ref = cell.robots[2]
    r = CellRobot(ref.name, ref.params, ref.program, dt_s, coarse_s, max_samples=None)
    tm = Cell([cell.robots[0], r], 4.0).timing
    for beta, T_b in [(1.0, 0.1), (0.5, 5.0), (0.31, math.inf), (0.1, 0.0)]:
        fused = r.energy(beta, T_b, tm)
        assert fused == r._energy_stages(beta, T_b, tm), (beta, T_b)
        assert fused.E_J == pytest.approx(r.period(beta, T_b, tm).E_J, rel=1e-9)
