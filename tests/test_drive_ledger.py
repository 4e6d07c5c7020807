"""Energy ledger: E_ac = E_mech,net + Σ losses + E_D + E_br + E_cab + ΔW_C."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from energy_sim.drive.brakes import brake_schedule
from energy_sim.drive.chain import PowerTrace, simulate_drive
from energy_sim.drive.ledger import energy_ledger
from energy_sim.drive.params import DriveParams
from energy_sim.drive.synthetic import synthetic_cycle

P = DriveParams()
DT = 1e-3


@pytest.fixture(scope="module")
def cycle_trace() -> PowerTrace:
    load = synthetic_cycle(DT, 20.0, seed=11)
    brakes = brake_schedule(load.moving, DT, T_b_s=0.5, dynamic_release_at_end=True)
    return simulate_drive(P, DT, load.tau_m, load.omega_m, brakes.gamma_br)


def test_ledger_closes_with_chopper_and_closed_brakes(cycle_trace: PowerTrace) -> None:
    tr = cycle_trace
    assert tr.gamma_D.sum() > 0 and (tr.gamma_br == 0).sum() > 1000
    led = energy_ledger(tr)
    assert led.relative_residual < 1e-9
    assert led.E_D_J > 0 and led.E_br_J < P.P_br_W * 20.0  # brakes were closed for a while
    for name in ("E_Cu_J", "E_Fe_J", "E_add_J", "E_inv_loss_J", "E_rec_loss_J", "E_br_J"):
        assert getattr(led, name) > 0, name
    assert led.E_cab_J == pytest.approx(P.P_cab_W * 20.0, rel=1e-12)


def test_ledger_terms_match_trace_integrals(cycle_trace: PowerTrace) -> None:
    tr = cycle_trace
    led = energy_ledger(tr)
    assert led.E_ac_J == pytest.approx(np.sum(tr.P_ac) * DT, rel=1e-12)
    assert led.dW_C_J == pytest.approx(tr.W_C[-1] - tr.W_C0, rel=1e-12)
    # rectifier side: ∫P_dc = ∫(P_inv + P_D) + ΔW_C
    dc = np.sum(tr.P_dc) * DT
    assert dc == pytest.approx(np.sum(tr.P_inv + tr.P_D) * DT + led.dW_C_J, rel=1e-12)


def test_ledger_detects_a_missing_term(cycle_trace: PowerTrace) -> None:
    led = energy_ledger(cycle_trace)
    assert abs(led.dW_C_J) > 1.0
    broken = dataclasses.replace(led, dW_C_J=0.0)  # forget the capacitor's energy
    assert broken.relative_residual > 1e-5
    broken = dataclasses.replace(led, E_D_J=0.0)  # forget the chopper
    assert broken.relative_residual > 1e-3
