"""Window means: exact for piecewise-constant traces and logs; coverage of the run."""

from __future__ import annotations

import numpy as np
import pytest

from energy_sim.calibration.grid import (
    log_means,
    meter_samples,
    model_means,
    trace_means,
    window_edges,
)
from energy_sim.exceptions import DataError
from energy_sim.io.power_log import PowerLog


def test_window_edges_merge_a_short_tail():
    assert window_edges(1.0, 0.25).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert window_edges(1.05, 0.25).tolist() == [0.0, 0.25, 0.5, 0.75, 1.05]  # 0.05 s joins
    assert window_edges(1.2, 0.25).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0, 1.2]
    assert window_edges(0.1, 0.25).tolist() == [0.0, 0.1]


def test_trace_means_are_exact_for_piecewise_constant_power():
    # rows of 1 ms and 50 ms (a move, then a standstill), power 1000 W then 200 W
    t = np.concatenate([np.arange(0, 0.5, 1e-3), 0.5 + np.arange(0, 1.0, 0.05)])
    dt = np.diff(np.append(t, 1.5))
    P = np.where(t < 0.5, 1000.0, 200.0)
    means = trace_means(t, dt, P, [0.0, 0.4, 0.6, 1.5])
    assert means == pytest.approx([1000.0, (0.1 * 1000 + 0.1 * 200) / 0.2, 200.0], rel=1e-12)
    # the mean over the whole run is the energy over the duration
    (whole,) = trace_means(t, dt, P, [0.0, 1.5])
    assert whole * 1.5 == pytest.approx(np.sum(P * dt), rel=1e-12)


def test_log_means_hold_samples_and_shift_by_t0():
    t = 10.0 + np.arange(0.0, 2.0, 0.1)  # 10 Hz, starting at 10 s
    P = np.arange(20.0) * 10.0
    log = PowerLog(t, P)
    means = log_means(log, 10.0, [0.0, 0.5, 2.0])
    assert means == pytest.approx([np.mean(P[:5]), np.mean(P[5:])], rel=1e-12)
    # a log that stops one sample short still covers (its last sample holds 0.1 s)
    assert log_means(log, 10.0, [0.0, 2.0]) == pytest.approx([np.mean(P)], rel=1e-12)


def test_a_log_that_misses_the_run_is_refused():
    log = PowerLog(np.arange(0.0, 5.0, 0.1), np.ones(50))
    with pytest.raises(
        DataError, match=r"samples at t_s = 0 \.\. 4\.9 s, the run needs 1 \.\. 7 s"
    ):
        log_means(log, 1.0, [0.0, 6.0])
    with pytest.raises(DataError, match=r"the run needs -1 \.\. 2 s"):
        log_means(log, -1.0, [0.0, 3.0])


def test_meter_samples_of_a_trace_give_back_its_window_means():
    t = np.arange(0.0, 3.0, 1e-3)
    P = 500.0 + 400.0 * np.sign(np.sin(7 * t))
    t_log, P_log = meter_samples(t, 1e-3, P, 50.0)
    assert len(t_log) == 150 and t_log[1] == pytest.approx(0.02)
    log = PowerLog(t_log, P_log)
    edges = window_edges(3.0, 0.2)
    assert log_means(log, 0.0, edges) == pytest.approx(trace_means(t, 1e-3, P, edges), rel=1e-9)


def test_instant_readings_of_the_model_match_an_instant_log_of_it():
    """samples: instant — the model sampled at the log's stamps and read linearly like the
    log: a log of the trace's own values at its stamps gives the same window means, also
    with the run placed a shift later."""
    t = np.arange(0.0, 3.0, 1e-3)
    P = 500.0 + 400.0 * np.sign(np.sin(7 * t)) + 50.0 * t
    stamps = np.arange(0.0, 3.0, 0.05)
    edges = window_edges(3.0, 0.2)
    for shift in (0.0, 0.013):
        at = np.clip(np.searchsorted(t, stamps - shift, side="right") - 1, 0, len(t) - 1)
        log = PowerLog(stamps, P[at])
        measured = log_means(log, 0.0, edges, samples="instant")
        model = model_means(t, 1e-3, P, edges, shift, "instant", stamps)
        assert model == pytest.approx(measured, rel=1e-12)
    # and the mean reading of the model is the trace's own window means, shifted
    assert model_means(t, 1e-3, P, edges, 0.1) == pytest.approx(
        trace_means(t, 1e-3, P, edges - 0.1), rel=1e-12
    )
