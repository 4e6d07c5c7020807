"""Whole drive chain: hand-computed cases, the two faces, time-step convergence."""

from __future__ import annotations

import numpy as np
import pytest

from energy_sim.drive.brakes import BrakeSchedule, brake_schedule
from energy_sim.drive.chain import AverageCurrents, DriveChain, PowerTrace, simulate_drive
from energy_sim.drive.dc_bus import voltage_bounds
from energy_sim.drive.ledger import energy_ledger
from energy_sim.drive.params import DriveParams
from energy_sim.drive.synthetic import SyntheticLoad, synthetic_cycle
from energy_sim.exceptions import DriveError

P = DriveParams()  # KR210-class defaults
DT = 1e-3
U_D = P.bus.U_dcd_V
E_0 = 0.5 * P.bus.C_dc_F * (P.bus.U_dc0_V**2 - U_D**2)  # 35.5 J above U_dc,d at the start
P_BR, P_CAB = 165.0, 254.0  # Σ brake coils, cabinet (kr210.py)
REC = P.rectifier


def constant_load(tau: list[float], omega: list[float], N: int) -> tuple[np.ndarray, np.ndarray]:
    return np.tile(tau, (N, 1)), np.tile(omega, (N, 1))


def check_physics(tr: PowerTrace) -> None:
    """Invariants of every run: ledger closes, P_ac >= 0, U_dc inside the derived bounds."""
    led = energy_ledger(tr)
    assert led.relative_residual < 1e-9, led
    assert np.all(tr.P_ac >= 0.0) and np.all(tr.P_dc >= 0.0)
    lo, hi = voltage_bounds(P.bus, tr.dt, tr.P_inv)
    assert lo * (1 - 1e-12) <= tr.U_dc.min() and tr.U_dc.max() <= hi * (1 + 1e-12)


def motor_inverter(axis: int, tau: float, omega: float) -> float:
    """P_mel + P_inv,loss of one axis by hand, Meike (16)-(22), with I_avg = |I_ph|."""
    m, inv = P.motors[axis], P.inverters[axis]
    I = tau / m.k_t_Nm_A
    S = (
        tau * omega
        + 3 * I**2 * m.resistance_ohm(100.0)
        + abs(omega) / m.omega_N_rad_s * (m.P_Fe_N_W)
    )
    P_mel = S / (1 - 0.005) if S >= 0 else S / (1 + 0.005)
    loss = inv.P_loss_N_W * (0.8 * I**2 / inv.I_N_A**2 + 0.2 * abs(I) / inv.I_N_A)
    return P_mel + loss


def rectifier_loss(P_dc: float, P_dc_mean: float) -> float:
    return REC.P_loss_N_W * (0.8 * (P_dc / U_D / 25.0) ** 2 + 0.2 * P_dc_mean / U_D / 25.0)


def test_standstill_holding_against_gravity() -> None:
    N = 1000
    tau, omega = constant_load([0, 9.0, 6.0, 0, 0, 0], [0.0] * 6, N)
    tr = simulate_drive(P, DT, tau, omega)
    # pure copper (+ additional) losses: no iron, no shaft power
    assert np.all(tr.P_Fe == 0.0) and np.all(tr.P_m == 0.0)
    np.testing.assert_allclose(tr.P_Cu[:, 1], 3 * 5.0**2 * 0.52576, rtol=1e-12)  # 39.432 W
    np.testing.assert_allclose(tr.P_Cu[:, 2], 3 * (6 / 1.8) ** 2 * 0.6572, rtol=1e-12)
    P_inv = motor_inverter(1, 9.0, 0.0) + motor_inverter(2, 6.0, 0.0)
    assert P_inv == pytest.approx(234.62, abs=0.01)  # 39.63 + 106.5 (A2) + 22.02 + 66.45 (A3)
    np.testing.assert_allclose(tr.P_inv, P_inv, rtol=1e-12)
    # the capacitor first gives its 35.5 J above U_dc,d, then the rectifier carries the load
    n_free = int(E_0 // (P_inv * DT))
    assert np.all(tr.P_dc[:n_free] == 0.0)
    np.testing.assert_allclose(tr.P_dc[n_free + 1 :], P_inv, rtol=1e-9)
    P_dc_mean = P_inv - E_0 / (N * DT)  # "run" average of I_dc·U_dc,d
    steady = P_inv + rectifier_loss(P_inv, P_dc_mean) + P_BR + P_CAB
    np.testing.assert_allclose(tr.P_ac[n_free + 1 :], steady, rtol=1e-9)
    led = energy_ledger(tr)
    assert led.dW_C_J == pytest.approx(-E_0, rel=1e-9)
    assert led.E_Fe_J == 0.0 and led.E_D_J == 0.0
    check_physics(tr)


def test_brakes_closed_means_drives_off() -> None:
    tau, omega = constant_load([0, 9.0, 6.0, 0, 0, 0], [0.0] * 6, 500)
    tr = simulate_drive(P, DT, tau, omega, gamma_br=np.zeros(500, dtype=np.int8))
    np.testing.assert_array_equal(tr.P_ac, P_CAB)
    assert np.all(tr.P_inv == 0.0) and np.all(tr.P_br == 0.0) and np.all(tr.P_Cu == 0.0)
    np.testing.assert_allclose(tr.U_dc, P.bus.U_dc0_V, rtol=1e-15)
    check_physics(tr)


def test_constant_speed() -> None:
    N = 600
    tau, omega = constant_load([2.5, 0, 0, 0, 0, 0], [300.0, 0, 0, 0, 0, 0], N)
    tr = simulate_drive(P, DT, tau, omega)
    A1 = P.motors[0]
    P_Fe = 300.0 / (100 * np.pi) * A1.P_Fe_N_W  # Meike (19), ω_N = 3000 rpm
    np.testing.assert_allclose(tr.P_Fe[:, 0], P_Fe, rtol=1e-12)
    np.testing.assert_array_equal(tr.P_m[:, 0], 750.0)
    P_inv = motor_inverter(0, 2.5, 300.0)
    np.testing.assert_allclose(tr.P_inv, P_inv, rtol=1e-12)
    np.testing.assert_allclose(tr.P_dc[-100:], P_inv, rtol=1e-9)
    check_physics(tr)


def test_isolated_braking_move_charges_capacitor_and_cycles_chopper() -> None:
    # A1 brakes from 450 rad/s to rest in 0.3 s against −15 N·m, then stands still.
    N = 1000
    omega = np.zeros((N, 6))
    omega[:300, 0] = np.linspace(450.0, 0.0, 300, endpoint=False)
    tau = np.zeros((N, 6))
    tau[:300, 0] = -15.0
    tr = simulate_drive(P, DT, tau, omega)
    assert np.all(tr.P_inv[:250] < 0)  # near rest the copper losses outweigh regeneration
    assert np.all(tr.P_dc[:300] == 0.0)  # nothing from the grid while braking
    U_prev = np.concatenate(([P.bus.U_dc0_V], tr.U_C[:-1]))
    on = np.flatnonzero(np.diff(tr.gamma_D.astype(int), prepend=0) == 1)
    off = np.flatnonzero(np.diff(tr.gamma_D.astype(int), prepend=0) == -1)
    assert len(on) >= 2 and len(off) >= 2
    assert np.all(U_prev[on] >= P.bus.U_on_V)  # trips at U_on
    assert np.all(U_prev[off] <= P.bus.U_off_V)  # releases at U_off
    assert np.all(U_prev[off - 1] > P.bus.U_off_V)
    led = energy_ledger(tr)
    assert led.E_mech_net_J == pytest.approx(-15.0 * 0.5 * 450.0 * 0.3, rel=1e-2)
    assert led.E_D_J > 0.5 * (-led.E_mech_net_J - led.E_losses_J - 400.0)
    assert tr.U_C[-1] > U_D  # the charge left on the capacitor stays there
    check_physics(tr)


def test_two_axes_exchange_energy_through_the_bus() -> None:
    N = 800
    tau, omega = constant_load([10.0, -5.0, 0, 0, 0, 0], [300.0, 300.0, 0, 0, 0, 0], N)
    both = simulate_drive(P, DT, tau, omega)
    P1, P2 = motor_inverter(0, 10.0, 300.0), motor_inverter(1, -5.0, 300.0)
    assert P2 < 0 < P1 + P2  # A2 regenerates, A1 takes it and more
    np.testing.assert_allclose(both.P_inv, P1 + P2, rtol=1e-12)
    np.testing.assert_allclose(both.P_dc[-200:], P1 + P2, rtol=1e-9)
    np.testing.assert_allclose(both.U_C[-200:], U_D, rtol=1e-12)  # nothing stored
    assert np.all(both.gamma_D == 0)
    tau1 = tau.copy()
    tau1[:, 1] = 0.0
    omega1 = omega.copy()
    omega1[:, 1] = 0.0
    alone = simulate_drive(P, DT, tau1, omega1)
    saved = energy_ledger(alone).E_ac_J - energy_ledger(both).E_ac_J
    assert saved == pytest.approx(-P2 * N * DT, rel=0.02)  # A2's regeneration feeds A1
    check_physics(both)


def _cycle(
    dt: float, T_b: float = 1.0, seconds: float = 20.0
) -> tuple[SyntheticLoad, BrakeSchedule]:
    load = synthetic_cycle(dt, seconds, seed=3)
    brakes = brake_schedule(load.moving, dt, T_b_s=T_b)
    return load, brakes


@pytest.mark.parametrize("mode", ["fixed", "running"])
def test_step_face_equals_whole_trace(mode: str) -> None:
    load, brakes = _cycle(DT)
    assert brakes.n_closings > 0
    whole = simulate_drive(P, DT, load.tau_m, load.omega_m, brakes.gamma_br)
    avg = whole.avg if mode == "fixed" else "running"
    if mode == "running":
        whole = simulate_drive(P, DT, load.tau_m, load.omega_m, brakes.gamma_br, avg="running")
    assert whole.gamma_D.sum() > 10  # chopper stretches are covered
    chain = DriveChain(P, DT, avg=avg)
    samples = [
        chain.step(load.tau_m[j], load.omega_m[j], int(brakes.gamma_br[j]))
        for j in range(len(load.moving))
    ]
    streamed = chain.collect(samples)
    for name in PowerTrace.__dataclass_fields__:
        a, b = getattr(streamed, name), getattr(whole, name)
        if name == "avg":
            for x, y in zip(a, b, strict=True):
                np.testing.assert_allclose(x, y, rtol=1e-12)
        elif name == "bus_final":
            assert a == b
        else:
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            scale = float(np.max(np.abs(b))) if b.size else 0.0
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale, err_msg=name)
    check_physics(whole)


def test_time_step_convergence() -> None:
    results = []
    for dt in (1e-3, 2.5e-4):
        load, brakes = _cycle(dt, T_b=2.0, seconds=30.0)
        tr = simulate_drive(P, dt, load.tau_m, load.omega_m, brakes.gamma_br)
        check_physics(tr)
        episodes = int(np.sum(np.diff(tr.gamma_D.astype(int), prepend=0) == 1))
        results.append((energy_ledger(tr), episodes, float(tr.P_D.max()) * dt))
    (L1, n1, drain1), (L2, _, _) = results
    assert L1.E_ac_J == pytest.approx(L2.E_ac_J, rel=5e-3)  # acceptance: within 0.5 %
    assert L1.E_mech_net_J == pytest.approx(L2.E_mech_net_J, rel=5e-3)
    # The chopper switches off at U_off within a step, so its energy no longer
    # carries a whole step's drain P_D·Δt per episode (up to n1·drain1 before);
    # what is left of the Δt dependence is small, everything else agrees to 0.1 %.
    assert n1 > 10
    assert abs(L1.E_D_J - L2.E_D_J) < min(0.03 * L2.E_D_J, 0.5 * n1 * drain1)
    dE, dD = L1.E_ac_J - L2.E_ac_J, L1.E_D_J - L2.E_D_J
    assert abs(dE - dD) < 1e-3 * L2.E_ac_J


def test_cycle_energy_lands_in_the_papers_regime() -> None:
    load, brakes = _cycle(DT, T_b=5.0, seconds=60.0)
    tr = simulate_drive(P, DT, load.tau_m, load.omega_m, brakes.gamma_br)
    mean = float(np.mean(tr.P_ac))
    assert 0.6e3 < mean < 2.5e3  # Meike Table III: 1.1-1.9 kW per robot
    check_physics(tr)


def test_fixed_average_currents_are_used() -> None:
    tau, omega = constant_load([0, 9.0, 0, 0, 0, 0], [0.0] * 6, 200)
    base = simulate_drive(P, DT, tau, omega)
    avg = AverageCurrents(np.array([0, 10.0, 0, 0, 0, 0]), 0.0)
    more = simulate_drive(P, DT, tau, omega, avg=avg)
    inv = P.inverters[1]
    extra = 0.2 * inv.P_loss_N_W * (10.0 - 5.0) / inv.I_N_A  # fan term of (22)
    np.testing.assert_allclose(more.P_inv_loss[:, 1] - base.P_inv_loss[:, 1], extra, rtol=1e-9)


def test_bad_inputs_rejected() -> None:
    tau, omega = constant_load([0.0] * 6, [0.0] * 6, 10)
    with pytest.raises(DriveError, match="expected equal shapes"):
        simulate_drive(P, DT, tau[:, :5], omega[:, :5])
    with pytest.raises(DriveError, match="NaN"):
        simulate_drive(P, DT, np.full((10, 6), np.nan), omega)
    with pytest.raises(DriveError, match="gamma_br"):
        simulate_drive(P, DT, tau, omega, gamma_br=np.full(10, 2))
    with pytest.raises(DriveError, match="cannot know the whole-run mean"):
        DriveChain(P, DT, avg="run")  # type: ignore[arg-type]
    with pytest.raises(DriveError, match=r"expected shape \(6,\)"):
        DriveChain(P, DT).step(np.zeros(5), np.zeros(5))


def test_per_sample_steps() -> None:
    """Non-uniform steps (a slowed move at dt/β): ledger closes, energy as on a fine grid."""
    load, _ = _cycle(DT, seconds=10.0)
    N = len(load.moving)
    # the same cycle with every second sample dropped in the first half (steps of 2 ms)
    keep = np.concatenate([np.arange(0, N // 2, 2), np.arange(N // 2, N)])
    steps = np.diff(np.concatenate([keep, [N]])) * DT
    coarse = simulate_drive(P, steps, load.tau_m[keep], load.omega_m[keep])
    fine = simulate_drive(P, DT, load.tau_m, load.omega_m)
    check_physics(coarse)
    assert coarse.t[-1] == pytest.approx(fine.t[keep[-1]], abs=1e-12)
    L, Lf = energy_ledger(coarse), energy_ledger(fine)
    assert L.relative_residual < 1e-9
    assert L.E_cab_J == pytest.approx(Lf.E_cab_J, rel=1e-12)  # Σ P_cab·Δt = P_cab·T
    assert L.E_ac_J == pytest.approx(Lf.E_ac_J, rel=5e-3)
    # one step given as an array is the uniform path, bit for bit
    same = simulate_drive(P, np.full(N, DT), load.tau_m, load.omega_m)
    assert np.array_equal(same.P_ac, fine.P_ac) and same.dt == fine.dt
    with pytest.raises(DriveError, match=r"dt_s\[3\] = 0.0 s: every step must be > 0"):
        simulate_drive(P, np.where(np.arange(N) == 3, 0.0, DT), load.tau_m, load.omega_m)


@pytest.mark.parametrize("mode", ["fixed", "running"])
def test_bank_of_robots_equals_separate_chains(mode: str) -> None:
    """DriveBank (arrays over robots) = one DriveChain per robot, bit for bit."""
    from energy_sim.drive.chain import DriveBank

    loads = [_cycle(DT, T_b=T, seconds=8.0) for T in (2.0, 0.5, 5.0)]
    params = [P, P, DriveParams(P_cab_W=300.0)]
    wholes = [
        simulate_drive(p, DT, ld.tau_m, ld.omega_m, br.gamma_br)
        for p, (ld, br) in zip(params, loads, strict=True)
    ]
    avgs = [w.avg for w in wholes] if mode == "fixed" else "running"
    bank = DriveBank(params, DT, avg=avgs)
    chains = [
        DriveChain(p, DT, avg=a)
        for p, a in zip(params, avgs if mode == "fixed" else ["running"] * 3, strict=True)
    ]
    N = min(len(ld.moving) for ld, _ in loads)
    for j in range(N):
        tau = np.stack([ld.tau_m[j] for ld, _ in loads])
        omega = np.stack([ld.omega_m[j] for ld, _ in loads])
        gamma = np.array([br.gamma_br[j] for _, br in loads])
        b = bank.step(tau, omega, gamma)
        for r, chain in enumerate(chains):
            s = chain.step(tau[r], omega[r], int(gamma[r]))
            assert s.P_ac == b.P_ac[r] and s.U_dc == b.U_dc[r] and s.P_D == b.P_D[r]
            np.testing.assert_array_equal(s.P_mel, b.P_mel[r])
    assert bank.bus_states == tuple(c.bus_state for c in chains)


def test_bank_rejects_bad_input() -> None:
    from energy_sim.drive.chain import DriveBank

    bank = DriveBank([P, P], DT)
    with pytest.raises(DriveError, match=r"expected shapes \(2, 6\), \(2, 6\), \(2,\)"):
        bank.step(np.zeros((3, 6)), np.zeros((3, 6)), np.ones(3))
    with pytest.raises(DriveError, match="NaN or inf"):
        bank.step(np.full((2, 6), np.nan), np.zeros((2, 6)), np.ones(2))
    with pytest.raises(DriveError, match="must be 0 or 1"):
        bank.step(np.zeros((2, 6)), np.zeros((2, 6)), np.array([1, 2]))
    with pytest.raises(DriveError, match="cannot know the whole-run mean"):
        DriveBank([P], DT, avg="run")  # type: ignore[arg-type]
