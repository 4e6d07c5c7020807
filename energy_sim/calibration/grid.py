"""The common grid on which measured and simulated power are compared: window means.

A power meter logs at its own rate (10 Hz to kHz, possibly irregular); the
model's trace has its own steps (1 ms in moves, 50 ms in standstills). Both
are reduced to the mean power over the same windows [a_k, b_k) of width
``window_s`` laid from the run's start (the last window may be shorter; one
under half a window is merged into the one before), so that logs of any rate
compare without resampling noise:

* the simulated trace is piecewise constant (row j holds over [t_j, t_j + Δt_j),
  the drive chain's rectangle rule), so its window mean is exact;
* the measured log is read the same way: each sample holds until the next
  (the last for the median interval) — exact for a meter that logs the mean
  power of each interval stamped at its start, and for the trace files this
  package writes; for instantaneous readings the error is of the order of one
  sample interval's change, small against windows of several samples. A log
  may start up to one sample interval late (its first value is held back).

The window mean is also what a meter's averaging interval reports, and window
means of noisy samples have the noise divided by √(samples per window).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from energy_sim.exceptions import DataError
from energy_sim.io.power_log import PowerLog

Array = NDArray[np.float64]


def window_edges(duration_s: float, window_s: float) -> Array:
    """Edges 0 = a_0 < … < a_K = duration [s] of windows ``window_s`` wide, shape (K + 1,)."""
    if not (duration_s > 0 and window_s > 0):
        raise DataError(f"duration {duration_s!r} s and window {window_s!r} s: must be > 0")
    n = int(np.floor(duration_s / window_s + 1e-9))
    edges = np.arange(n + 1) * window_s
    tail = duration_s - edges[-1]
    if n == 0 or tail >= 0.5 * window_s:
        return np.append(edges, duration_s)  # a last, shorter window
    edges[-1] = duration_s  # a short tail (or rounding) joins the window before
    return edges


def trace_means(t: ArrayLike, dt: ArrayLike, P: ArrayLike, edges: ArrayLike) -> Array:
    """Window means [W] of a piecewise-constant trace (rows [t_j, t_j + Δt_j)), shape (K,).

    ``edges`` are relative to ``t[0]`` (the run's start).
    """
    t = np.asarray(t, dtype=float)
    steps = np.broadcast_to(np.asarray(dt, dtype=float), t.shape)
    P = np.asarray(P, dtype=float)
    nodes = np.append(t, t[-1] + steps[-1]) - t[0]
    cum = np.concatenate([[0.0], np.cumsum(P * steps)])
    x = np.asarray(edges, dtype=float)
    j = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(P) - 1)
    E = cum[j] + (x - nodes[j]) * P[j]
    return np.diff(E) / np.diff(x)


def log_means(log: PowerLog, t0_s: float, edges: ArrayLike) -> Array:
    """Window means [W] of a measured log (each sample held until the next), shape (K,).

    The windows are ``t0_s + edges`` in the log's time. The last sample holds
    for the median interval; the log must cover the windows to within one
    sample interval (:func:`check_coverage`), the first value held back to the
    run's start if needed.
    """
    x = t0_s + np.asarray(edges, dtype=float)
    check_coverage(log, float(x[0]), float(x[-1]))
    t, P = log.t, log.P_ac
    if x[0] < t[0]:  # hold the first value back to the run's start
        t, P = np.append(x[0], t), np.append(P[0], P)
    steps = np.append(np.diff(t), max(log.interval_s, x[-1] - t[-1]))
    return trace_means(t, steps, P, x - t[0])


def check_coverage(log: PowerLog, start_s: float, end_s: float) -> None:
    """Raise :class:`DataError` unless the log spans [start, end] to one sample interval."""
    gap = log.interval_s * (1.0 + 1e-9)
    if log.t[0] > start_s + gap or log.t[-1] + gap < end_s - 1e-9:
        raise DataError(
            f"the log has samples at t_s = {log.t[0]:.6g} .. {log.t[-1]:.6g} s, the run needs "
            f"{start_s:.6g} .. {end_s:.6g} s (t0_s plus the run's {end_s - start_s:.6g} s); "
            "record the whole run or set t0_s"
        )


def meter_samples(t: ArrayLike, dt: ArrayLike, P: ArrayLike, rate_hz: float) -> tuple[Array, Array]:
    """What an averaging power meter at ``rate_hz`` logs of a trace: (t_s, P_ac_W) (M,).

    Sample k is the mean power over [k/rate, (k + 1)/rate) of the run, stamped
    at its start (the reading :func:`log_means` assumes); for synthetic logs
    (tests, benchmarks) — add the meter's noise to P.
    """
    t = np.asarray(t, dtype=float)
    steps = np.broadcast_to(np.asarray(dt, dtype=float), t.shape)
    duration = float(t[-1] + steps[-1] - t[0])
    step = 1.0 / rate_hz
    stamps = np.arange(0.0, duration - 1e-9, step)
    edges = np.append(stamps, duration)
    return t[0] + stamps, trace_means(t, steps, P, edges)
