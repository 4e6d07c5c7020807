"""Closed form (Carabin (7), corrected (8), (9)) against the MuJoCo simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_close
from scipy.optimize import minimize_scalar

from energy_sim.axis.closed_form import (
    coefficients,
    move_energy,
    optimal_t1_roots,
    round_trip_energy,
)
from energy_sim.axis.model import AxisParams, CartesianAxis
from energy_sim.axis.profiles import PtpProfile
from energy_sim.axis.study import simulated_round_trip_J

GRID_T = [0.7, 1.0, 1.37, 2.0, 3.0]
GRID_RATIO = [0.1, 0.25, 1 / 3, 0.45, 0.5]


@pytest.mark.parametrize("kind", ["trapezoidal", "cycloidal"])
def test_simulation_equals_closed_form_on_a_grid(axis, kind):
    """MuJoCo path = closed form within 0.1 % over (T, t1/T), both profiles."""
    worst = 0.0
    for T in GRID_T:
        for r in GRID_RATIO:
            prof = PtpProfile(kind, 0.25, T, r * T, r * T)
            closed = round_trip_energy(prof, axis.params)
            sim = simulated_round_trip_J(axis, prof, 1e-3)
            worst = max(worst, abs(sim / closed - 1))
    assert worst < 1e-3, f"worst relative deviation {worst:.2e}"
    assert worst < 1e-6, "segment-aligned sampling keeps the 1 ms integral near exact"


@pytest.mark.parametrize("kind", ["trapezoidal", "cycloidal"])
def test_unequal_ramps_and_inclined_axis(axis_scene, kind):
    params = AxisParams(incline_deg=15.0, load_mass_kg=60.0)
    ax = CartesianAxis(axis_scene, params)
    prof = PtpProfile(kind, 0.3, 1.2, 0.2, 0.5)
    for direction in (1, -1):
        exact = move_energy(prof, params, direction)
        err_1ms = ax.simulate(prof.sample(1e-3), direction).net_J - exact
        err_01ms = ax.simulate(prof.sample(1e-4), direction).net_J - exact
        assert abs(err_1ms) < 1e-5 * exact, f"dir {direction}: {err_1ms:.3e} J"
        # the only difference is the trapezoid rule's O(dt²) error: 10× finer, 100× smaller
        if abs(err_1ms) > 1e-9 * exact:
            assert 50 < abs(err_1ms / err_01ms) < 200


def test_cycloidal_formula_is_the_corrected_8(axis):
    """The misprinted (8) (½c1π²/t1 + c1π²/t3) disagrees with the simulation."""
    prof = PtpProfile("cycloidal", 0.25, 1.0, 0.2, 0.4)
    c = coefficients(axis.params)
    L, T, t1, t3 = 0.25, 1.0, 0.2, 0.4
    misprint = (
        (
            0.5 * c.c1 * math.pi**2 / t1
            + c.c1 * math.pi**2 / t3
            + 4 * c.c2 * (T - t1 - t3)
            + 1.5 * c.c2 * (t1 + t3)
        )
        * L**2
        / (2 * T - t1 - t3) ** 2
        + c.c3 * L
        + c.c4 * T
    )
    sim = axis.simulate(prof.sample(1e-3)).net_J
    assert sim == pytest.approx(move_energy(prof, axis.params), rel=1e-5)
    assert abs(sim / misprint - 1) > 0.01


@pytest.mark.parametrize("kind", ["trapezoidal", "cycloidal"])
@pytest.mark.parametrize("T", [0.6, 1.0, 2.5])
def test_t1_roots_are_the_minimisers(kind, T):
    params = AxisParams()
    roots = optimal_t1_roots(kind, T, params)
    assert len(roots) == 1

    def energy(x: float) -> float:
        return round_trip_energy(PtpProfile(kind, 0.25, T, x, x), params)

    res = minimize_scalar(energy, bounds=(1e-3, T / 2), method="bounded", options={"xatol": 1e-10})
    assert roots[0] == pytest.approx(res.x, rel=1e-6)


def test_printed_10_is_the_derivative_of_the_misprinted_8():
    """Anti-test: Carabin (10)'s cubic does not minimise the corrected (8)."""
    params = AxisParams(motor_inertia_kg_m2=0.05, viscous_friction_N_s_per_m=400.0)
    c = coefficients(params)
    T, k = 1.0, c.c1 * math.pi**2
    printed = np.roots([10 * c.c2, -6 * T * c.c2, -9 * k, 3 * T * k])
    printed = [r.real for r in printed if abs(r.imag) < 1e-12 and 0 < r.real < T / 2]
    true = optimal_t1_roots("cycloidal", T, params)
    assert abs(printed[0] - true[0]) > 1e-3


def test_coefficients_match_hand_values():
    c = coefficients(AxisParams())
    # hand evaluation of Carabin (3) and the c_i with Table 1 (see tests' docstring)
    K_r = 0.25 / (6 * 2 * math.pi)
    b1, b2 = 305.5 * K_r / 1.15, 0.161 * K_r / 1.15
    b3 = (1.17e-2 / K_r + 95 * K_r) / 1.15
    b5 = 3.65 * b2 + 0.726 / K_r
    assert_close(
        [c.c1, c.c2, c.c3, c.c4],
        [b3 * 3.65 * b3, b2 * b5, b1 * b5 + b2 * 3.65 * b1, b1 * 3.65 * b1],
        rtol=1e-14,
        what="c1..c4",
    )
    assert c.c1 == pytest.approx(15.8218, rel=1e-5) and c.c4 == pytest.approx(11.3276, rel=1e-5)
