"""The common grid on which measured and simulated power are compared: window means.

A power meter logs at its own rate (10 Hz to kHz, possibly irregular); the
model's trace has its own steps (1 ms in moves, 50 ms in standstills). Both
are reduced to the mean power over the same windows [a_k, b_k) of width
``window_s`` laid from the run's start (the last window may be shorter; one
under half a window is merged into the one before), so that logs of any rate
compare without resampling noise:

* the simulated trace is piecewise constant (row j holds over [t_j, t_j + Δt_j),
  the drive chain's rectangle rule), so its window mean is exact;
* a measured log is read as its meter produced it (``samples``): ``mean`` —
  each sample is the mean power up to the next (an averaging meter; also the
  trace files this package writes), held until the next; ``instant`` — each
  sample is the power at its stamp, linear in between, and the model is then
  sampled at the same stamps and read the same way. A log may start up to one
  sample interval late (its first value is held back).

Meters stamp their samples at the start, the middle or the end of an interval,
and their clocks are not the controller's: a shift of half an interval moves
steep power edges (kW per 0.1 s) enough to bias a fit. The calibration
therefore fits each log's time shift within ``align_s`` (see
:mod:`energy_sim.calibration.setup`); :func:`model_means` places the model
``shift_s`` later than the windows.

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


def log_means(log: PowerLog, t0_s: float, edges: ArrayLike, samples: str = "mean") -> Array:
    """Window means [W] of a measured log, shape (K,).

    The windows are ``t0_s + edges`` in the log's time; the log must cover them
    to within one sample interval (:func:`check_coverage`). ``samples``:

    * ``"mean"`` — each sample is the mean power up to the next one (an
      averaging meter): held until the next, the last for the median interval;
    * ``"instant"`` — each sample is the power at its stamp: linear between
      samples, the end values held to the run's ends.
    """
    x = t0_s + np.asarray(edges, dtype=float)
    check_coverage(log, float(x[0]), float(x[-1]))
    t, P = log.t, log.P_ac
    if x[0] < t[0]:  # hold the first value back to the run's start
        t, P = np.append(x[0], t), np.append(P[0], P)
    if samples == "instant":
        return _linear_means(t, P, x)
    steps = np.append(np.diff(t), max(log.interval_s, x[-1] - t[-1]))
    return trace_means(t, steps, P, x - t[0])


def _linear_means(t: Array, P: Array, x: Array) -> Array:
    """Window means over the edges ``x`` of the linear interpolant of (t, P), ends held."""
    if x[-1] > t[-1]:
        t, P = np.append(t, x[-1]), np.append(P, P[-1])
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    h = x - t[i]
    slope = (P[i + 1] - P[i]) / (t[i + 1] - t[i])
    E = cum[i] + h * P[i] + 0.5 * slope * h * h  # exact integral of the interpolant
    return np.diff(E) / np.diff(x)


def model_means(
    t: ArrayLike,
    dt: ArrayLike,
    P: ArrayLike,
    edges: ArrayLike,
    shift_s: float = 0.0,
    samples: str = "mean",
    stamps: ArrayLike | None = None,
) -> Array:
    """Window means [W] of a simulated trace as a log of kind ``samples`` shows them.

    The run (rows [t_j, t_j + Δt_j), from its start) is placed ``shift_s`` later
    than the windows ``edges``; its first and last rows are held beyond its
    ends. ``"mean"``: the trace's exact window means (what an averaging meter
    integrates). ``"instant"``: the trace's values at the log's ``stamps``
    (relative to the run's start), read linearly like the log itself.
    """
    t = np.asarray(t, dtype=float)
    steps = np.broadcast_to(np.asarray(dt, dtype=float), t.shape)
    P = np.asarray(P, dtype=float)
    x = np.asarray(edges, dtype=float)
    if samples != "instant":
        return trace_means(t, steps, P, x - shift_s)
    s = np.asarray(stamps, dtype=float) - shift_s
    nodes = np.append(t, t[-1] + steps[-1]) - t[0]
    values = P[np.clip(np.searchsorted(nodes, s, side="right") - 1, 0, len(P) - 1)]
    st = np.asarray(stamps, dtype=float)
    if x[0] < st[0]:
        st, values = np.append(x[0], st), np.append(values[0], values)
    return _linear_means(st, values, x)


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
