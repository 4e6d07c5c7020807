"""Named trace columns of one robot: the one place that turns stage records into columns.

Every trace writer (CSV, Parquet) and the rerun recording take their columns
from :func:`trace_columns`, so names, units and order are the same
everywhere. Every name carries its unit after the last underscore-separated
token (``P_ac_W``, ``U_dc_V``, ``t_s``); ``gamma_br`` and ``gamma_D`` are
dimensionless 0/1. Order:

1. robot signals (:data:`ROBOT_COLUMNS`): t_s, P_ac_W, P_rec_W, P_rec_loss_W,
   P_dc_W, P_C_W, P_D_W, P_inv_W, P_br_W, P_cab_W, U_dc_V, U_C_V, W_C_J,
   I_dc_A, gamma_br, gamma_D;
2. per axis A1..An (:data:`AXIS_COLUMNS`): A{i}_P_m_W, A{i}_P_mel_W,
   A{i}_P_Cu_W, A{i}_P_Fe_W, A{i}_P_add_W, A{i}_P_inv_loss_W, A{i}_I_ph_A;
3. per axis from the motion and the loads (:func:`axis_columns`): A{i}_q_rad,
   A{i}_qd_rad_s, A{i}_qdd_rad_s2, A{i}_tau_I_Nm, A{i}_tau_g_Nm, A{i}_f_Nm,
   A{i}_tau_m_Nm, A{i}_omega_m_rad_s (or the caller's own, in its order).
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from energy_sim.drive.chain import PowerTrace
from energy_sim.dynamics.loads import JointLoads
from energy_sim.exceptions import DriveError
from energy_sim.motion.program import Motion

#: (column name, PowerTrace attribute) of the robot-level signals.
ROBOT_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t_s", "t"),
    ("P_ac_W", "P_ac"),
    ("P_rec_W", "P_rec"),
    ("P_rec_loss_W", "P_rec_loss"),
    ("P_dc_W", "P_dc"),
    ("P_C_W", "P_C"),
    ("P_D_W", "P_D"),
    ("P_inv_W", "P_inv"),
    ("P_br_W", "P_br"),
    ("P_cab_W", "P_cab"),
    ("U_dc_V", "U_dc"),
    ("U_C_V", "U_C"),
    ("W_C_J", "W_C"),
    ("I_dc_A", "I_dc"),
    ("gamma_br", "gamma_br"),
    ("gamma_D", "gamma_D"),
)
#: (column suffix, PowerTrace attribute) of the per-axis drive signals.
AXIS_COLUMNS: tuple[tuple[str, str], ...] = (
    ("P_m_W", "P_m"),
    ("P_mel_W", "P_mel"),
    ("P_Cu_W", "P_Cu"),
    ("P_Fe_W", "P_Fe"),
    ("P_add_W", "P_add"),
    ("P_inv_loss_W", "P_inv_loss"),
    ("I_ph_A", "I_ph"),
)
#: unit suffixes accepted on extra per-axis column names.
UNITS = (
    "rad",
    "rad_s",
    "rad_s2",
    "m",
    "m_s",
    "m_s2",
    "N",
    "Nm",
    "W",
    "A",
    "V",
    "J",
    "s",
    "K",
    "degC",
    "1",
)
_EXTRA = re.compile(r"^[A-Za-z][A-Za-z0-9_]*?_(" + "|".join(UNITS) + r")$")
_AXIS = re.compile(r"^(A[1-9][0-9]*)_(.+)$")
#: the 0/1 state columns: stored as int8 (everything else is float64).
STATE_COLUMNS = ("gamma_br", "gamma_D")
#: unit suffix → unit symbol, longest suffix first (``rad_s2`` before ``rad_s`` and ``s``).
_SYMBOLS = {
    "rad_s2": "rad/s²",
    "rad_s": "rad/s",
    "m_s2": "m/s²",
    "m_s": "m/s",
    "degC": "°C",
    "rad": "rad",
    "Nm": "N·m",
    "W": "W",
    "A": "A",
    "V": "V",
    "J": "J",
    "N": "N",
    "m": "m",
    "s": "s",
    "K": "K",
    "1": "1",
}


def column_unit(name: str) -> str:
    """Unit symbol of a trace column from its name: ``P_ac_W`` → ``W``, ``A2_qd_rad_s`` → ``rad/s``.

    The state columns (:data:`STATE_COLUMNS`) are dimensionless (``1``); a name
    without a known unit suffix raises :class:`DriveError`.
    """
    if name in STATE_COLUMNS:
        return "1"
    for suffix, symbol in _SYMBOLS.items():
        if name.endswith("_" + suffix) and len(name) > len(suffix) + 1:
            return symbol
    raise DriveError(f"column {name!r}: no unit suffix; allowed: {', '.join(UNITS)}")


def split_column(name: str) -> tuple[str | None, str, str]:
    """(axis or None, quantity, unit symbol) of a column: ``A2_tau_m_Nm`` → ("A2", "tau_m", "N·m").

    ``P_ac_W`` → (None, "P_ac", "W"); the states keep their name (``gamma_br``, unit "1").
    """
    unit = column_unit(name)
    if name in STATE_COLUMNS:
        return None, name, unit
    suffix = next(s for s, sym in _SYMBOLS.items() if sym == unit and name.endswith("_" + s))
    stem = name[: -len(suffix) - 1]
    axis = _AXIS.match(stem)
    if axis:
        return axis.group(1), axis.group(2), unit
    return None, stem, unit


def column_dtype(name: str) -> np.dtype:
    """Storage type of a trace column: int8 for the 0/1 states, float64 otherwise."""
    return np.dtype(np.int8) if name in STATE_COLUMNS else np.dtype(np.float64)


def axis_columns(motion: Motion, loads: JointLoads, trace: PowerTrace) -> dict[str, np.ndarray]:
    """Per-axis (N, n) columns of the motion and loads for the trace's N rows.

    The motor torque and speed are the trace's own (gated by the brakes).
    """
    n = len(trace.t)
    return {
        "q_rad": motion.q[:n],
        "qd_rad_s": motion.qd[:n],
        "qdd_rad_s2": motion.qdd[:n],
        "tau_I_Nm": loads.tau_I[:n],
        "tau_g_Nm": loads.tau_g[:n],
        "f_Nm": loads.f[:n],
        "tau_m_Nm": trace.tau_m,
        "omega_m_rad_s": trace.omega_m,
    }


def trace_columns(
    trace: PowerTrace, axis: Mapping[str, ArrayLike] | None = None
) -> dict[str, NDArray[np.float64]]:
    """All columns of a trace file, in order: {name: (N,) array}.

    ``axis``: extra per-axis columns {suffix: (N, n)}, e.g. :func:`axis_columns`.
    """
    N, n = trace.P_m.shape
    out = {name: np.asarray(getattr(trace, attr)) for name, attr in ROBOT_COLUMNS}
    per_axis: list[tuple[str, np.ndarray]] = [
        (suffix, getattr(trace, attr)) for suffix, attr in AXIS_COLUMNS
    ]
    for name, values in (axis or {}).items():
        if not _EXTRA.match(name):
            raise DriveError(
                f"axis column {name!r}: must be an identifier ending in a unit, one of "
                f"{', '.join('_' + u for u in UNITS)} (e.g. 'q_rad', 'tau_I_Nm')"
            )
        if name in {s for s, _ in per_axis}:
            raise DriveError(f"axis column {name!r}: given twice or clashes with a built-in")
        arr = np.asarray(values, dtype=float)
        if arr.shape != (N, n):
            raise DriveError(f"axis column {name!r}: expected shape ({N}, {n}), got {arr.shape}")
        per_axis.append((name, arr))
    for suffix, arr in per_axis:
        for i in range(n):
            out[f"A{i + 1}_{suffix}"] = arr[:, i]
    return out
