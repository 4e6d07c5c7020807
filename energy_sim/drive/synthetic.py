"""Synthetic motor loads of a KR210-class robot, to develop, test and benchmark the chain.

Not a dynamics model: each axis is a rigid motor-side inertia with a constant
gravity torque and linear friction (Meike (7), motor side), driven through
point-to-point moves with a cycloidal speed profile and standstills between
them. The numbers are estimates sized so that the peaks match a KR210-class
drive (docs/kr210_parameters.md §8): motor speeds up to ~450 rad/s (n_max 4500 rpm),
reflected inertias J_link/G² + J_rotor ≈ 4-12·10⁻³ kg·m², gravity torques of
the balanced A2 and of A3 near their rated torques.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from energy_sim.checks import check_positive

#: estimates per axis (motor side): inertia [kg m²], gravity [N m], Coulomb [N m],
#: viscous [N m s/rad]; §8 rotor inertias + link inertia / G², §8 friction / G.
J_M = (0.012, 0.012, 0.008, 0.0015, 0.0012, 0.0006)
TAU_G = (0.0, 9.0, 6.0, 0.4, 0.8, 0.1)
K_C = (0.7, 0.6, 0.5, 0.2, 0.15, 0.1)
K_V = (0.006, 0.005, 0.003, 0.001, 0.0008, 0.0004)


class SyntheticLoad(NamedTuple):
    """Motor loads per sample: shapes (N, 6), and the motion flag (N,)."""

    tau_m: NDArray[np.float64]  #: motor torque [N·m]
    omega_m: NDArray[np.float64]  #: motor speed [rad/s]
    moving: NDArray[np.bool_]  #: any axis in motion


def cycloidal_move(t: NDArray[np.float64], T: float, dtheta: float) -> tuple[NDArray, NDArray]:
    """Speed ω [rad/s] and acceleration [rad/s²] of a cycloidal move of ``dtheta`` [rad]
    in ``T`` [s], at times ``t`` in [0, T) [s]."""
    w = 2.0 * np.pi / T
    return dtheta / T * (1.0 - np.cos(w * t)), dtheta / T * w * np.sin(w * t)


def synthetic_cycle(
    dt_s: float, duration_s: float = 60.0, seed: int = 0, speed_scale: float = 1.0
) -> SyntheticLoad:
    """A seeded cycle of moves (0.6-2 s, all axes together) and standstills (0.3-5 s).

    ``speed_scale`` scales the peak speeds (1: up to ~450 rad/s on A1-A3).
    """
    check_positive("dt_s", dt_s, "s")
    check_positive("duration_s", duration_s, "s")
    rng = np.random.default_rng(seed)
    N = round(duration_s / dt_s)
    t = np.arange(N) * dt_s
    omega = np.zeros((N, 6))
    acc = np.zeros((N, 6))
    peak = np.array([450.0, 430.0, 450.0, 550.0, 520.0, 520.0]) * speed_scale
    start = 0.2
    while True:
        T = float(rng.uniform(0.6, 2.0))
        if start + T > duration_s - 2.0:
            break
        sel = (t >= start) & (t < start + T)
        dtheta = rng.uniform(-1.0, 1.0, 6) * peak * T / 2.0  # cycloid peak = 2·Δθ/T
        w, a = cycloidal_move(t[sel, None] - start, T, dtheta[None, :])
        omega[sel], acc[sel] = w, a
        start += T + float(rng.uniform(0.3, 5.0))
    moving = np.any(omega != 0.0, axis=1)
    tau = (
        np.asarray(J_M) * acc
        + np.asarray(TAU_G)
        + np.asarray(K_C) * np.sign(omega)
        + np.asarray(K_V) * omega
    )
    return SyntheticLoad(tau_m=tau, omega_m=omega, moving=moving)
