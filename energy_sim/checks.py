"""Checks shared by the self-validating parameter types.

Every parameter type of the physics layer is a frozen dataclass that checks
itself in ``__post_init__`` with these helpers, so an API user gets the same
one-line :class:`~energy_sim.exceptions.ParameterError` as a scenario file.
The scenario layer validates YAML into the same dataclasses with pydantic;
:data:`SCHEMA_CONFIG` is the pydantic configuration they carry, written as a
plain dict so that the physics layer does not import pydantic.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from energy_sim.exceptions import ParameterError

#: ``__pydantic_config__`` of every parameter dataclass: unknown keys are errors.
SCHEMA_CONFIG: dict = {"extra": "forbid"}


def check_positive(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is a finite number > 0, else raise ParameterError."""
    return _check(name, value, unit, lambda v: v > 0, "must be > 0")


def check_non_negative(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is a finite number >= 0, else raise ParameterError."""
    return _check(name, value, unit, lambda v: v >= 0, "must be >= 0")


def check_fraction(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it lies in (0, 1], else raise ParameterError."""
    return _check(name, value, unit, lambda v: 0 < v <= 1, "must be in (0, 1]")


def check_finite(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is a finite number, else raise ParameterError."""
    return _check(name, value, unit, lambda v: True, "must be finite")


def check_range(name: str, value: float, low: float, high: float, unit: str = "") -> float:
    """Return ``value`` if ``low <= value <= high`` (and finite), else raise ParameterError."""
    return _check(name, value, unit, lambda v: low <= v <= high, f"must be in [{low:g}, {high:g}]")


def check_vector(name: str, value: Iterable[float], size: int | None, unit: str = "") -> tuple:
    """``value`` as a tuple of finite floats (of length ``size`` if given)."""
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        what = f"{size} numbers" if size is not None else "a list of numbers"
        raise ParameterError(f"{name} = {value!r}: must be {what} [{unit}]") from None
    if (size is not None and len(out) != size) or not all(math.isfinite(v) for v in out):
        what = f"{size} finite numbers" if size is not None else "finite numbers"
        raise ParameterError(f"{name} = {value!r}: must be {what} [{unit}]")
    return out


def check_inertia(name: str, value: Iterable[float]) -> tuple:
    """A rigid body's inertia about its CoM [kg m²]: (Ixx, Iyy, Izz) or, full, (Ixx, Iyy,
    Izz, Ixy, Ixz, Iyz) in MuJoCo's ``fullinertia`` order; principal moments > 0 and
    satisfying the triangle inequality (A + B >= C). Returns the tuple of floats.
    """
    n = len(value) if isinstance(value, tuple | list) else 0
    if n not in (3, 6):
        raise ParameterError(
            f"{name} = {value!r}: must be 3 (diagonal) or 6 (full) numbers [kg m^2]"
        )
    inertia = check_vector(name, value, n, "kg m^2")
    principal = np.linalg.eigvalsh(inertia_matrix(inertia))
    a, b, c = np.sort(principal)
    if a <= 0 or a + b < c * (1.0 - 1e-9):
        moments = tuple(float(x) for x in np.round(principal, 6))
        raise ParameterError(
            f"{name} = {inertia!r}: principal moments {moments} must be > 0 and satisfy the "
            "triangle inequality (A + B >= C)"
        )
    return inertia


def inertia_matrix(inertia: tuple) -> np.ndarray:
    """3×3 inertia matrix of (Ixx, Iyy, Izz) or (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) [kg m²]."""
    if len(inertia) == 3:
        return np.diag(inertia)
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _check(name: str, value: float, unit: str, ok, rule: str) -> float:
    if isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r}: must be a number, not a boolean")
    try:
        finite = math.isfinite(value)
    except TypeError:
        raise ParameterError(f"{name} = {value!r}: must be a number") from None
    if not finite or not ok(value):
        suffix = f" {unit}" if unit else ""
        raise ParameterError(f"{name} = {value!r}{suffix}: {rule}")
    return value
