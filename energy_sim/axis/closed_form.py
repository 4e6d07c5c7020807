"""Closed-form energy of Carabin & Scalera (2020) for the 1-DOF axis.

Coefficients b1..b6 (3) and c1..c4 (below (8)); energy per move of the
trapezoidal profile (7) and of the cycloidal profile (8) **as corrected** in the
errata (docs/errata.md): integrating (4) over profile (6) gives ½·c1·π²·(1/t1 + 1/t3),
where the paper prints ½·c1·π²/t1 + c1·π²/t3.

For a move in direction s = ±1 on an axis inclined so that +x is uphill, the
load term m·g·K_r of (1) enters b1 with sign s; the energy formula is otherwise
unchanged (the current and voltage flip sign together with q̇).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from energy_sim.axis.model import AxisParams
from energy_sim.axis.profiles import PtpProfile


class CarabinCoefficients(NamedTuple):
    """c1..c4 of Carabin (7)-(8) for one move direction [SI: J·s³/m², …]."""

    c1: float
    c2: float
    c3: float
    c4: float


def coefficients(params: AxisParams, direction: int = 1) -> CarabinCoefficients:
    """Carabin (3) and the c_i below (8), for a move in ``direction`` (±1)."""
    p = params
    K_r, K_t, R = p.K_r, p.torque_constant_Nm_per_A, p.winding_resistance_ohm
    b1 = (direction * p.gravity_along_axis_N + p.coulomb_friction_N) * K_r / K_t  # (3)
    b2 = p.viscous_friction_N_s_per_m * K_r / K_t
    b3 = (p.motor_inertia_kg_m2 / K_r + p.load_mass_kg * K_r) / K_t
    b4, b5, b6 = R * b1, R * b2 + p.back_emf_V_s_per_rad / K_r, R * b3
    return CarabinCoefficients(b3 * b6, b2 * b5, b1 * b5 + b2 * b4, b1 * b4)


def move_energy(profile: PtpProfile, params: AxisParams, direction: int = 1) -> float:
    """Energy [J] of one move, Carabin (7) (trapezoidal) or corrected (8)."""
    p = profile
    return move_energies(p.kind, params, direction, p.L_m, p.T_s, p.t1_s, p.t3_s)


def move_energies(kind: str, params: AxisParams, direction: int, L, T, t1, t3):
    """:func:`move_energy` of profile ``kind`` for floats or arrays of (L [m], T [s],
    t1 [s], t3 [s]) (validated by the caller, as :class:`PtpProfile` does): the same
    operations in the same order for both, so an array's elements equal the floats'
    bit for bit (the batched environment relies on it)."""
    c = coefficients(params, direction)
    span = 2 * T - t1 - t3
    den = span * span  # products, not ** (libm's pow and numpy's square may differ by an ulp)
    L2 = L * L
    if kind == "trapezoidal":
        return (  # Carabin (7)
            c.c4 * T
            + c.c3 * L
            + c.c2 * 4 * L2 * (T - 2 / 3 * t1 - 2 / 3 * t3) / den
            + c.c1 * 4 * L2 * (t1 + t3) / (den * t1 * t3)
        )
    inner = (  # Carabin (8), corrected first term (errata (docs/errata.md))
        0.5 * c.c1 * math.pi**2 * (1 / t1 + 1 / t3)
        + 4 * c.c2 * (T - t1 - t3)
        + 1.5 * c.c2 * (t1 + t3)
    )
    return inner * L2 / den + c.c3 * L + c.c4 * T


def round_trip_energy(profile: PtpProfile, params: AxisParams) -> float:
    """Energy [J] of a round trip (out and back), as reported in Carabin Table 2."""
    return move_energy(profile, params, 1) + move_energy(profile, params, -1)


def optimal_t1_roots(kind: str, T_s: float, params: AxisParams) -> list[float]:
    """Stationary points t1 = t3 in (0, T/2) of the energy at fixed T.

    Roots of dE/dt1 = 0: the cubic numerator of Carabin (9) (trapezoidal), and
    for the cycloidal profile the derivative of the *corrected* (8). Both c1
    and c2 are independent of the move direction, so the roots hold for the
    round trip as well.

    Carabin (10) as printed, 10c2·t³ − 6T·c2·t² − 9c1π²·t + 3T·c1π², is the
    derivative of the *misprinted* (8) (its c1 terms are 1.5× too large); the
    corrected (8) gives 10c2·t³ − 6T·c2·t² − 6c1π²·t + 2T·c1π² (tests check
    it against a numerical minimisation of (8)).
    """

    c = coefficients(params)
    T = T_s
    if kind == "trapezoidal":
        # Carabin (9): 2c2 t^3 - T c2 t^2 - 9 c1 t + 3 T c1 = 0
        poly = [2 * c.c2, -T * c.c2, -9 * c.c1, 3 * T * c.c1]
    else:
        # d(corrected Carabin (8))/dt1 with t1 = t3 (see docstring on (10)).
        k = c.c1 * math.pi**2
        poly = [10 * c.c2, -6 * T * c.c2, -6 * k, 2 * T * k]
    roots = np.roots(poly)
    real = [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < T / 2]
    return sorted(real)


def motor_peaks(profile: PtpProfile, params: AxisParams, direction: int) -> tuple[float, float]:
    """Peak motor speed [rad/s] and peak |torque| [N·m] of one move, exactly (Carabin (1)).

    Along the move, τ(t) = J·a(t) + f_v·K_r·v(t) + c with J = j_m/K_r + m·K_r
    and c = (f_s + s·m·g·sin θ)·K_r for direction s (a, v the profile's). Its
    extremes lie at the phase ends (trapezoidal: τ is linear in each phase)
    and, for the cycloidal ramps, where dτ/dθ = 0:
    c + f_v·K_r·v0/2 ± √((J·A)² + (f_v·K_r·v0/2)²) with A the ramp's peak acceleration.
    """
    p = profile
    w, tau = motor_peaks_of(p.kind, params, direction, p.v0, p.t1_s, p.t3_s)
    return float(w), float(tau)


def motor_peaks_of(kind: str, params: AxisParams, direction: int, v0, t1, t3):
    """:func:`motor_peaks` for floats or arrays of (cruise speed v0 [m/s], t1 [s], t3 [s]),
    the same operations for both (as :func:`move_energies`)."""
    p = params
    K_r = p.K_r
    J = p.motor_inertia_kg_m2 / K_r + p.load_mass_kg * K_r
    c = (p.coulomb_friction_N + direction * p.gravity_along_axis_N) * K_r
    fv = p.viscous_friction_N_s_per_m * K_r * v0  # friction torque at cruise speed
    if kind == "trapezoidal":
        A, D = v0 / t1, v0 / t3
        cand = (J * A + c, J * A + fv + c, fv + c, -J * D + fv + c, -J * D + c)
    else:
        A, D = math.pi * v0 / (2 * t1), math.pi * v0 / (2 * t3)
        h = 0.5 * fv
        cand = (c, fv + c, h + c + np.hypot(J * A, h), h + c - np.hypot(J * D, h))
    peak = np.abs(cand[0])
    for x in cand[1:]:
        peak = np.maximum(peak, np.abs(x))
    return v0 / K_r, peak
