"""The bounded 1-D minimiser of the project: a grid, then bounded Brent.

Both optimisation problems of the papers are one-dimensional and may have
several local minima: the energy of the Carabin axis over T or t1/T (Carabin
Sec. 3) and the energy signature E_k(β) of a robot of the Meike cell (51),
whose kink at T_b = t_r separates two basins. :func:`grid_minimum` therefore
evaluates a grid first, then refines the lowest local minima of the grid —
each optionally on a finer grid over its bracket, then with bounded Brent
(:func:`scipy.optimize.minimize_scalar`) — and keeps the best point seen. Any
minimum whose basin is wider than the grid spacing is found.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from energy_sim.checks import check_positive
from energy_sim.exceptions import ParameterError


class Minimum(NamedTuple):
    """Result of :func:`grid_minimum`."""

    x: float  #: minimiser
    fx: float  #: f(x)
    evaluations: int  #: calls of f (grid points + refinement)
    at_bound: bool  #: x lies within 1e-3 of the range's span from one of its ends


def grid_minimum(
    f: Callable[[float], float],
    grid: ArrayLike,
    values: ArrayLike | None = None,
    *,
    xatol: float,
    candidates: int = 1,
    fine_step: float | None = None,
    name: str = "f",
) -> Minimum:
    """Global minimum of ``f`` over [grid[0], grid[-1]] (``grid`` sorted, unique).

    ``values``: f on the grid if already known (not counted as evaluations).
    The ``candidates`` lowest local minima of the grid (ends included; a flat
    run counts once) are refined: on a grid of ``fine_step`` over the
    candidate's bracket (if given), then by bounded
    Brent to ``xatol`` between the neighbours of the best point. The lowest
    value seen wins. Every value of f must be finite (ParameterError naming
    ``name`` otherwise).
    """
    x = np.asarray(grid, dtype=float)
    if x.ndim != 1 or x.size == 0 or np.any(np.diff(x) <= 0):
        raise ParameterError(f"grid = {x!r}: must be a non-empty increasing 1-D array")
    check_positive("xatol", xatol)
    if candidates < 1:
        raise ParameterError(f"candidates = {candidates!r}: must be >= 1")
    if fine_step is not None:
        check_positive("fine_step", fine_step)
    evaluations = 0

    def F(b: float) -> float:
        nonlocal evaluations
        evaluations += 1
        return finite_value(name, b, f(b))

    if values is None:
        fx = np.array([F(float(b)) for b in x])
    else:
        fx = np.asarray(values, dtype=float)
        if fx.shape != x.shape:
            raise ParameterError(f"values: expected shape {x.shape}, got {fx.shape}")
        for b, v in zip(x, fx, strict=True):
            finite_value(name, float(b), v)
    i = int(np.argmin(fx))
    best_x, best_f = float(x[i]), float(fx[i])
    if x.size > 1:
        from scipy.optimize import minimize_scalar

        for c in local_minima(fx)[:candidates]:
            lo, hi = float(x[max(c - 1, 0)]), float(x[min(c + 1, x.size - 1)])
            if fine_step is not None:
                fine = np.linspace(lo, hi, math.ceil((hi - lo) / fine_step - 1e-9) + 1)
                fine_values = np.array([F(float(b)) for b in fine])
                j = int(np.argmin(fine_values))
                if fine_values[j] < best_f:
                    best_x, best_f = float(fine[j]), float(fine_values[j])
                lo, hi = float(fine[max(j - 1, 0)]), float(fine[min(j + 1, fine.size - 1)])
            res = minimize_scalar(F, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
            if res.fun < best_f:
                best_x, best_f = float(res.x), float(res.fun)
    span = float(x[-1] - x[0])
    at_bound = bool(span > 0 and min(best_x - x[0], x[-1] - best_x) < 1e-3 * span)
    return Minimum(best_x, best_f, evaluations, at_bound)


def local_minima(values: NDArray) -> list[int]:
    """Indices of the local minima of ``values`` (ends included), lowest first.

    A flat run of equal values counts once (its first point), so a plateau
    cannot fill every candidate slot.
    """
    n = values.size
    idx = [
        i
        for i in range(n)
        if (i == 0 or values[i] < values[i - 1]) and (i == n - 1 or values[i] <= values[i + 1])
    ]
    if not idx:  # constant: the first point
        idx = [0]
    return sorted(idx, key=lambda i: values[i])


def finite_value(name: str, x: float, value: object) -> float:
    """``value`` as a float if finite, else ParameterError naming ``name(x)``."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v):
        raise ParameterError(f"{name}({x!r}) = {value!r}: must be a finite number")
    return v
