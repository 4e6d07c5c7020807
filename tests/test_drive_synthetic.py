"""Synthetic KR210-class loads used to develop and benchmark the chain."""

from __future__ import annotations

import numpy as np

from energy_sim.drive.synthetic import cycloidal_move, synthetic_cycle


def test_cycloidal_move_covers_its_distance_and_stops() -> None:
    t = np.arange(0, 1.0, 1e-4)
    w, a = cycloidal_move(t, 1.0, 200.0)
    assert abs(np.sum(w) * 1e-4 - 200.0) < 1e-6
    assert abs(w.max() - 400.0) < 1e-3  # peak 2·Δθ/T
    assert abs(np.sum(a) * 1e-4) < 1e-6  # rest to rest


def test_cycle_is_seeded_and_sized_like_a_kr210() -> None:
    a = synthetic_cycle(1e-3, 30.0, seed=5)
    b = synthetic_cycle(1e-3, 30.0, seed=5)
    np.testing.assert_array_equal(a.tau_m, b.tau_m)
    assert a.tau_m.shape == a.omega_m.shape == (30_000, 6)
    assert 0.1 < a.moving.mean() < 0.8
    n_max_rpm = np.array([4500, 4500, 4600, 6000, 5700, 5700])  # docs/kr210_parameters.md §8
    assert np.all(np.abs(a.omega_m).max(axis=0) < n_max_rpm * 2 * np.pi / 60)
    assert np.all(a.omega_m[~a.moving] == 0.0)
    assert not np.array_equal(synthetic_cycle(1e-3, 30.0, seed=6).tau_m, a.tau_m)
