"""The fast period evaluation: cached = whole trace, periodic DC bus, fixed fan currents."""

from __future__ import annotations

import numpy as np
import pytest

from energy_sim.cell.period import IDLE_BUS, Cell, rebase
from energy_sim.cell.study import BRAKE_DELAYS_S, run_cell_study
from energy_sim.drive import simulate_drive
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.drive.ledger import energy_ledger
from energy_sim.scenario import build_cell, load_scenario


@pytest.fixture(scope="module")
def cell(repo_root):
    return build_cell(load_scenario(repo_root / "scenarios" / "welding_cell.yaml")).cell


LEDGER_FIELDS = (
    "E_ac_J",
    "E_mech_net_J",
    "E_Cu_J",
    "E_Fe_J",
    "E_add_J",
    "E_inv_loss_J",
    "E_rec_loss_J",
    "E_D_J",
    "E_br_J",
    "E_cab_J",
)


@pytest.mark.parametrize("k", [0, 1, 2, 3], ids=["R1", "R2", "R3", "R4"])
def test_cached_evaluation_equals_the_whole_trace(cell, k):
    """Across β in [β_min, 1] and the three T_b: energy, every ledger part, periodic state."""
    robot, tm = cell.robots[k], cell.timing
    betas = np.unique(np.linspace(tm.beta_min[k], 1.0, 7))
    for T_b in BRAKE_DELAYS_S:
        for beta in betas:
            fast = robot.energy(float(beta), T_b, tm)
            full = robot.period(float(beta), T_b, tm)
            assert fast.E_J == pytest.approx(full.E_J, rel=1e-9), (beta, T_b)
            for name in LEDGER_FIELDS:
                a, b = getattr(fast.ledger, name), getattr(full.ledger, name)
                assert a == pytest.approx(b, rel=1e-9, abs=1e-9 * full.E_J), (name, beta, T_b)
            assert fast.start == full.start
            assert fast.period_s == full.period_s and fast.brake_cycles == full.brake_cycles
            p = fast.parts
            assert p.program_J + p.move_home_J + p.hold_J + p.brakes_closed_J == fast.E_J
            assert abs(fast.ledger.residual_J) < 1e-9 * fast.E_J
            assert abs(fast.ledger.dW_C_J) < 1e-9  # periodic: the bus ends as it starts


def test_forbidden_zone_is_evaluated_alike(cell):
    k, tm = 2, cell.timing
    beta = 0.6 * tm.beta_min[k]
    fast, full = cell.robots[k].energy(beta, 5.0, tm), cell.robots[k].period(beta, 5.0, tm)
    assert fast.forbidden and fast.E_J == pytest.approx(full.E_J, rel=1e-9)


def _tiled(robot, tm, beta, T_b, n):
    """The whole-trace inputs of ``n`` consecutive periods, end to end."""
    p = robot._parts(beta, T_b, tm)
    motion, loads = robot.period_motion(beta, T_b, tm)
    from energy_sim.dynamics.loads import motor_loads

    motor = motor_loads(loads, motion.qd, robot.robot.gear)
    gamma = (motion.t < p.t_close - 1e-12).astype(np.int8)
    steps = np.diff(motion.t)
    return (
        np.tile(steps, n),
        np.tile(motor.tau_m[:-1], (n, 1)),
        np.tile(motor.omega_m[:-1], (n, 1)),
        np.tile(gamma[:-1], n),
        len(steps),
    )


@pytest.mark.parametrize(("k", "T_b"), [(0, 0.1), (1, 5.0), (3, 20.0)])
def test_consecutive_periods_give_n_times_the_periodic_energy(cell, k, T_b):
    robot, tm = cell.robots[k], cell.timing
    beta = 0.5 * (1.0 + tm.beta_min[k])
    periodic = robot.energy(beta, T_b, tm)
    avg = robot._cached(tm).avg
    steps, tau, omega, gamma, rows = _tiled(robot, tm, beta, T_b, 4)
    d = robot.params.drive
    # from the periodic state: 4 periods cost 4 times one
    run = simulate_drive(d, steps, tau, omega, gamma, avg=avg, bus_state=periodic.start)
    assert energy_ledger(run).E_ac_J == pytest.approx(4 * periodic.E_J, rel=1e-9)
    end = rebase(run.bus_final)  # the bus ends as it started (rounding of |S| ~ 1e5 J)
    assert end.gamma_D == periodic.start.gamma_D
    assert end.m_J == pytest.approx(periodic.start.m_J, abs=1e-6)
    # from an idle bus: after the first period the cycle is periodic
    cold = simulate_drive(d, steps, tau, omega, gamma, avg=avg, bus_state=IDLE_BUS)
    per_period = np.add.reduceat(cold.P_ac * cold.steps_s, np.arange(0, 4 * rows, rows))
    np.testing.assert_allclose(per_period[1:], periodic.E_J, rtol=1e-9)


def test_the_periodic_state_keeps_the_charge_left_when_the_brakes_close(cell):
    """R1 (the leader) closes its brakes only with T_b < t_t: then charge stays in the bus."""
    tm = cell.timing
    r1 = cell.robots[0]
    charge = lambda s: s.S_J - s.m_J  # noqa: E731
    assert r1.energy(1.0, 20.0, tm).start == IDLE_BUS  # brakes open all period: drained
    kept = charge(r1.energy(1.0, 0.1, tm).start)
    assert (
        10.0
        < kept
        < 0.5
        * r1.params.drive.bus.C_dc_F
        * (r1.params.drive.bus.U_on_V**2 - r1.params.drive.bus.U_dcd_V**2)
    )
    # the capacitor's charge supplies the next program start: the period costs less than
    # one started from an idle bus by about that charge
    p = r1._parts(1.0, 0.1, tm)
    steps, tau, omega, gamma, _ = _tiled(r1, tm, 1.0, 0.1, 1)
    cold = simulate_drive(
        r1.params.drive, steps, tau, omega, gamma, avg=r1._cached(tm).avg, bus_state=IDLE_BUS
    )
    saved = energy_ledger(cold).E_ac_J - r1.energy(1.0, 0.1, tm).E_J
    assert saved == pytest.approx(kept, rel=0.05)
    del p


def test_fan_currents_are_those_of_the_reference_cycle(cell):
    """O1 is evaluated with its own run averages; other (β, T_b) reuse them (decision)."""
    tm = cell.timing
    for k, robot in enumerate(cell.robots):
        ref = robot._period(robot._parts(1.0, 20.0, tm), 20.0, "run")
        assert robot.energy(1.0, 20.0, tm).E_J == pytest.approx(ref.E_J, rel=1e-12)
        beta = tm.beta_min[k] if tm.beta_min[k] < 1 else 1.0
        own = robot._period(robot._parts(beta, 0.1, tm), 0.1, "run")
        fixed = robot.energy(beta, 0.1, tm)
        # the fan term is small: k_igbt = 0.79 puts 21 % of the inverters' rated losses on
        # the mean current, and the mean of another (beta, T_b) differs by a few per cent
        assert fixed.E_J == pytest.approx(own.E_J, rel=5e-3)


def test_batch_evaluation_equals_single(cell):
    tm, r = cell.timing, cell.robots[1]
    betas = np.linspace(tm.beta_min[1], 1.0, 9)
    np.testing.assert_array_equal(
        r.energies(betas, 5.0, tm), [r.energy(float(b), 5.0, tm).E_J for b in betas]
    )


def test_study_beta_opt_is_that_of_whole_trace_energies(cell):
    """The fast path changes no optimum: β_opt equal within the search resolution."""
    sub = Cell([cell.robots[0], cell.robots[1]], cell.timing.t_t_s)  # R1 keeps t_gc

    class Slow:
        def __init__(self, robot):
            self._r, self.name, self.timing = robot, robot.name, robot.timing

        def energies(self, betas, T_b, tm):
            return np.array([self._r.period(float(b), T_b, tm).E_J for b in betas])

        def energy(self, beta, T_b, tm):
            return self._r.energy(beta, T_b, tm)

    class SlowCell:
        def __init__(self):
            self.robots = [Slow(r) for r in sub.robots]
            self.timing = sub.timing

        def energy(self, k, beta, T_b):
            return sub.robots[k].period(beta, T_b, sub.timing).E_J

    fast = run_cell_study(sub, 0.04)
    slow = run_cell_study(SlowCell(), 0.04, verify=False)
    for a, b in zip(fast.robots, slow.robots, strict=True):
        for T_b in BRAKE_DELAYS_S:
            assert a.beta_opt[T_b].beta == pytest.approx(b.beta_opt[T_b].beta, abs=0.005)
            assert a.beta_opt[T_b].energy_J == pytest.approx(b.beta_opt[T_b].energy_J, rel=1e-9)


def test_the_merge_kernel_runs_to_the_end_when_trajectories_never_meet():
    """Two bus states that never meet (regeneration throughout): j = N, state of a."""
    from energy_sim.drive import kernels
    from energy_sim.drive.chain import drive_constants
    from energy_sim.drive.params import DriveParams

    d = drive_constants(DriveParams())
    N = 50
    qd = np.full((N, 6), -0.2)
    tau_g = np.zeros((N, 6))
    tau_I = np.full((N, 6), 50.0)  # braking: torque against the motion
    a, b = np.zeros(kernels.N_SUMS), np.zeros(kernels.N_SUMS)
    G = np.full(6, 100.0)
    j, S, m, _ = kernels.sums_merge(
        tau_I,
        tau_g,
        qd,
        np.full(N, 1e-3),
        1.0,
        np.zeros(6),
        np.zeros(6),
        G,
        d.K,
        np.zeros(6),
        d.Q,
        0.0,
        d.P_br,
        d.P_cab,
        d.B,
        0.0,
        -40.0,
        0,
        0.0,
        0.0,
        0,
        a,
        b,
    )
    assert j == N
    start_a = DcBusState(0.0, -40.0, 0)
    assert S - m > 40.0 and a[kernels.S_DC] == 0.0  # the capacitor charged, no rectifier power
    assert start_a.S_J - start_a.m_J == 40.0
