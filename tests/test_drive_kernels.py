"""The fused fast-period kernels equal the stage kernels and the Python homes, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from energy_sim.drive import kernels
from energy_sim.drive.chain import drive_constants
from energy_sim.drive.params import DriveParams
from energy_sim.dynamics.friction import FrictionParams
from energy_sim.dynamics.inverse import SplitTorques
from energy_sim.dynamics.loads import at_override, motor_loads
from energy_sim.motion.program import SETTLE_S, Motion, standstill_nodes

N_AXES = 6
D = drive_constants(DriveParams())
G = np.array([-180.0, 150.0, 140.0, -110.0, 90.0, 60.0])  # signed gears, as the KR 210
K_C = np.array([60.0, 80.0, 40.0, 10.0, 8.0, 5.0])
K_V = np.array([90.0, 120.0, 60.0, 12.0, 9.0, 4.0])
I_AVG = np.array([4.0, 6.0, 3.0, 1.0, 0.8, 0.5])
I_DC_AVG = 3.5


def _loads(rng, N):
    """A β = 1 split and joint speeds (N, 6): braking, motoring, braking, with noise and rests.

    The braking thirds charge the bus past U_on (the chopper runs), the motoring
    one drains it to U_dc,d (the rectifier conducts).
    """
    phase = np.where((np.arange(N) >= N // 3) & (np.arange(N) < 2 * N // 3), 1.0, -1.0)
    qd = 2.0 + rng.normal(0.0, 0.3, (N, N_AXES))
    qd[rng.random((N, N_AXES)) < 0.05] = 0.0  # at rest: Coulomb friction off
    qd[rng.random((N, N_AXES)) < 0.02] = 1e-17  # Ruckig's rest noise, below REST
    tau_I = 400.0 * phase[:, None] + rng.normal(0.0, 50.0, (N, N_AXES))
    tau_g = rng.normal(0.0, 100.0, (N, N_AXES))
    return tau_I, tau_g, qd


def _states():
    """Bus states (S, m, γ_D): idle, charged below U_on, above U_on, chopper on."""
    E_on, E_off = D.B[kernels.B_EON], D.B[kernels.B_EOFF]
    return [(0.0, 0.0, 0), (0.0, -0.5 * E_on, 0), (0.0, -1.2 * E_on, 0), (0.0, -E_off - 5.0, 1)]


def _split_sums(tau_I, tau_g, qd, dt, beta, state):
    out = np.zeros(kernels.N_SUMS)
    end = kernels.sums_split(
        tau_I,
        tau_g,
        qd,
        dt,
        beta,
        K_C,
        K_V,
        G,
        D.K,
        I_AVG,
        D.Q,
        I_DC_AVG,
        D.P_br,
        D.P_cab,
        D.B,
        *state,
        out,
    )
    return end, out


@pytest.mark.parametrize("N", [1, 255, 256, 257, 1000])
def test_scaled_split_equals_sums_split_on_the_scaled_steps(N):
    """Two passes per block, transposed inputs: the same numbers as sums_split, every field."""
    rng = np.random.default_rng(N)
    tau_I, tau_g, qd = _loads(rng, N)
    t_ref = 3.0 + np.cumsum(rng.uniform(5e-4, 2e-3, N))
    T = tuple(np.ascontiguousarray(x.T) for x in (tau_I, tau_g, qd))
    seen = np.zeros(kernels.N_SUMS)
    for beta in (1.0, 0.61, 0.3333333333333333, 0.02):
        t_end = t_ref[-1] + 1.3e-3 / beta
        t = t_ref[0] + (t_ref - t_ref[0]) / beta  # Meike (37), as CellRobot._parts
        dt = np.diff(np.append(t, t_end))
        for state in _states():
            ref_end, ref = _split_sums(tau_I, tau_g, qd, dt, beta, state)
            out = np.zeros(kernels.N_SUMS)
            end = kernels.sums_split_scaled(
                *T,
                t_ref,
                beta,
                t_end,
                K_C,
                K_V,
                G,
                D.K,
                I_AVG,
                D.Q,
                I_DC_AVG,
                D.P_br,
                D.P_cab,
                D.B,
                *state,
                out,
            )
            assert end == ref_end, (beta, state)
            np.testing.assert_array_equal(out, ref)
            seen = np.maximum(seen, ref)
    assert seen[kernels.S_D] > 0.0 and seen[kernels.S_DC] > 0.0  # chopper and rectifier ran


def test_scaled_split_sees_the_chopper_and_the_rectifier():
    """Braking then motoring: the chopper dissipates, then the rectifier feeds the bus."""
    N = 600
    qd = np.full((N, N_AXES), 2.0)
    tau_I = np.where(np.arange(N)[:, None] < 300, -400.0, 400.0) * np.ones(N_AXES)
    tau_g = np.zeros((N, N_AXES))
    t_ref = np.arange(N) * 1e-3
    dt = np.diff(np.append(t_ref, N * 1e-3))
    _, ref = _split_sums(tau_I, tau_g, qd, dt, 1.0, (0.0, 0.0, 0))
    out = np.zeros(kernels.N_SUMS)
    T = tuple(np.ascontiguousarray(x.T) for x in (tau_I, tau_g, qd))
    kernels.sums_split_scaled(
        *T,
        t_ref,
        1.0,
        N * 1e-3,
        K_C,
        K_V,
        G,
        D.K,
        I_AVG,
        D.Q,
        I_DC_AVG,
        D.P_br,
        D.P_cab,
        D.B,
        0.0,
        0.0,
        0,
        out,
    )
    np.testing.assert_array_equal(out, ref)
    assert out[kernels.S_D] > 50.0 and out[kernels.S_DC] > 1000.0
    assert out[kernels.S_T] == pytest.approx(0.6, rel=1e-12)


@pytest.mark.parametrize("t_close_at", [-1.0, 0.0, 0.3, 0.2 + 1e-13, math.inf])
def test_fast_hold_equals_sums_hold(t_close_at):
    """Drives on before the brake closing, off after: both loops, every start state."""
    tau_hold = np.array([0.0, 9.0, -7.5, 0.4, 0.3, 0.0])
    t0 = 12.0
    nodes = standstill_nodes(t0, t0 + 2.7, 1e-3, 0.05, extra=(t0 + t_close_at,))
    for state in _states():
        outs = [np.zeros(kernels.N_SUMS) for _ in range(4)]
        args = (tau_hold, nodes, t0 + t_close_at, D.K, I_AVG, D.Q, I_DC_AVG, D.P_br, D.P_cab, D.B)
        ref = kernels.sums_hold(*args, *state, outs[0], outs[1])
        new = kernels.sums_hold_fast(*args, *state, outs[2], outs[3])
        assert new == ref
        np.testing.assert_array_equal(outs[2], outs[0])
        np.testing.assert_array_equal(outs[3], outs[1])


def _nodes_cases():
    rng = np.random.default_rng(3)
    cases = [
        (5.0, 5.0, 1e-3, 0.05, 5.1),  # no wait
        (5.0, 4.0, 1e-3, 0.05, 4.5),  # negative duration
        (0.0, SETTLE_S, 1e-3, 0.05, 0.1),  # exactly the settling time
        (0.0, 0.15, 1e-3, 0.05, 0.0751),  # shorter than the settling time
        (3.0, 9.0, 1e-3, None, 4.0),  # no coarse step
        (3.0, 9.0, 1e-3, 1e-3, 4.0),  # coarse = fine
        (3.0, 9.0, 2e-3, 1e-3, 4.0),  # coarse < fine
        (3.0, 9.0, 1e-3, 0.05, math.inf),  # the brakes never close
        (3.0, 9.0, 1e-3, 0.05, 3.0),  # closing at the first node: not inside
        (3.0, 9.0, 1e-3, 0.05, 3.25 + 5e-13),  # within 1e-12 of a node: not added
        (3.0, 9.0, 1e-3, 0.05, 3.25 + 2e-12),  # just outside: added
    ]
    for _ in range(300):
        t0 = float(rng.uniform(0.0, 120.0))
        dur = float(rng.choice([rng.uniform(0.0, 0.4), rng.uniform(0.0, 40.0)]))
        dt = float(rng.choice([5e-4, 1e-3, 2e-3]))
        coarse = [None, 0.05, 0.1, dt][int(rng.integers(4))]
        extra = t0 + float(rng.uniform(-1.0, dur + 1.0))
        cases.append((t0, t0 + dur, dt, coarse, extra))
    return cases


def test_wait_nodes_equal_standstill_nodes():
    """The compiled twin gives the same instants, bit for bit, on 300+ random waits."""
    for t0, t1, dt, coarse, extra in _nodes_cases():
        ref = standstill_nodes(t0, t1, dt, coarse, extra=(extra,))
        got = kernels.wait_nodes(t0, t1, dt, -1.0 if coarse is None else coarse, SETTLE_S, extra)
        assert got.dtype == ref.dtype and np.array_equal(got, ref), (t0, t1, dt, coarse, extra)


def test_linspace_twin_equals_numpy_also_for_a_denormal_step():
    for start, stop, num in ((0.0, 1.0, 2), (3.0, 3.2, 201), (-1.0, 7.0, 33), (0.0, 1.5e-323, 10)):
        out = np.empty(num)
        kernels._linspace(start, stop, num, out, 0)
        np.testing.assert_array_equal(out, np.linspace(start, stop, num))


def test_split_load_is_the_beta_identity():
    """split_load = at_override + motor_loads (Meike (5), (7), (37)), samples and β."""
    rng = np.random.default_rng(11)
    N = 400
    tau_I, tau_g, qd = _loads(rng, N)
    t = np.arange(N) * 1e-3
    zeros = np.zeros((N, N_AXES))
    motion = Motion(t, zeros, qd, zeros, np.zeros(N, int), *(np.zeros(N, bool),) * 3)
    friction = FrictionParams(K_c_Nm=tuple(K_C), K_v_Nm_s_per_rad=tuple(K_V))
    loads_at = np.vectorize(kernels.split_load, otypes=[float, float])
    for beta in [*rng.uniform(0.02, 1.0, 25).tolist(), 1.0]:
        scaled, joint = at_override(motion, SplitTorques(tau_I, tau_g), friction, beta, 0.0)
        ref = motor_loads(joint, scaled.qd, G)
        tau_m, omega_m = loads_at(tau_I, tau_g, qd, beta, K_C, K_V, G)
        np.testing.assert_array_equal(omega_m, ref.omega_m)
        # β² is β·β here and β**2 (pow) in at_override: they differ by one ulp for ~0.1 % of β
        np.testing.assert_allclose(tau_m, ref.tau_m, rtol=4e-16, atol=1e-13)
