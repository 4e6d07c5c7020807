"""Trace files: one columnar CSV per robot and run, written atomically.

Format: UTF-8, comma-separated, one header row of column names, then one row
per sample; no comment lines, no index column. Every name carries its unit
after the last underscore-separated token (``P_ac_W``, ``U_dc_V``, ``t_s``);
``gamma_br`` and ``gamma_D`` are dimensionless 0/1. Column order:

1. robot signals (:data:`ROBOT_COLUMNS`): t_s, P_ac_W, P_rec_W, P_rec_loss_W,
   P_dc_W, P_C_W, P_D_W, P_inv_W, P_br_W, P_cab_W, U_dc_V, U_C_V, W_C_J,
   I_dc_A, gamma_br, gamma_D;
2. per axis A1..An (:data:`AXIS_COLUMNS`): A{i}_P_m_W, A{i}_P_mel_W,
   A{i}_P_Cu_W, A{i}_P_Fe_W, A{i}_P_add_W, A{i}_P_inv_loss_W, A{i}_I_ph_A;
3. caller's extra per-axis columns in the order given, as A{i}_<name>, e.g.
   q_rad, qd_rad_s, qdd_rad_s2, tau_I_Nm, tau_g_Nm, f_Nm, tau_m_Nm, omega_m_rad_s.

The file appears complete or not at all: it is written to a temporary file in
the same directory and renamed over the target (``os.replace``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from energy_sim.drive.chain import PowerTrace
from energy_sim.exceptions import DriveError
from energy_sim.output import atomic_file

#: (column name, PowerTrace attribute) of the robot-level signals.
ROBOT_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t_s", "t"), ("P_ac_W", "P_ac"), ("P_rec_W", "P_rec"), ("P_rec_loss_W", "P_rec_loss"),
    ("P_dc_W", "P_dc"), ("P_C_W", "P_C"), ("P_D_W", "P_D"), ("P_inv_W", "P_inv"),
    ("P_br_W", "P_br"), ("P_cab_W", "P_cab"), ("U_dc_V", "U_dc"), ("U_C_V", "U_C"),
    ("W_C_J", "W_C"), ("I_dc_A", "I_dc"), ("gamma_br", "gamma_br"), ("gamma_D", "gamma_D"),
)  # fmt: skip
#: (column suffix, PowerTrace attribute) of the per-axis signals.
AXIS_COLUMNS: tuple[tuple[str, str], ...] = (
    ("P_m_W", "P_m"), ("P_mel_W", "P_mel"), ("P_Cu_W", "P_Cu"), ("P_Fe_W", "P_Fe"),
    ("P_add_W", "P_add"), ("P_inv_loss_W", "P_inv_loss"), ("I_ph_A", "I_ph"),
)  # fmt: skip
#: unit suffixes accepted on extra column names.
UNITS = ("rad", "rad_s", "rad_s2", "Nm", "W", "A", "V", "J", "s", "K", "degC", "1")
_EXTRA = re.compile(r"^[A-Za-z][A-Za-z0-9_]*?_(" + "|".join(UNITS) + r")$")


def trace_columns(
    trace: PowerTrace, axis_columns: Mapping[str, ArrayLike] | None = None
) -> tuple[list[str], NDArray[np.float64]]:
    """Column names and the (N, n_columns) table that :func:`write_trace_csv` writes."""
    N, n = trace.P_m.shape
    names = [name for name, _ in ROBOT_COLUMNS]
    cols = [np.asarray(getattr(trace, attr), dtype=float) for _, attr in ROBOT_COLUMNS]
    per_axis: list[tuple[str, NDArray[np.float64]]] = [
        (suffix, getattr(trace, attr)) for suffix, attr in AXIS_COLUMNS
    ]
    for name, values in (axis_columns or {}).items():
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
            names.append(f"A{i + 1}_{suffix}")
            cols.append(arr[:, i])
    return names, np.column_stack(cols)


def write_trace_csv(
    path: str | os.PathLike[str],
    trace: PowerTrace,
    axis_columns: Mapping[str, ArrayLike] | None = None,
    *,
    float_format: str = "%.10g",
) -> Path:
    """Write ``trace`` (+ extra per-axis columns, each (N, n)) to ``path`` atomically.

    Returns the path. ``float_format``: printf format of every value (10
    significant digits by default; "%.17g" round-trips float64 exactly).
    """
    path = Path(path)
    names, table = trace_columns(trace, axis_columns)
    with atomic_file(path, newline="\n") as fh:
        np.savetxt(fh, table, fmt=float_format, delimiter=",", header=",".join(names),
                   comments="")  # fmt: skip
    return path


def read_trace_csv(path: str | os.PathLike[str]) -> dict[str, NDArray[np.float64]]:
    """Read a trace file back as {column name: (N,) array}."""
    path = Path(path)
    with path.open(encoding="utf-8") as fh:
        names = fh.readline().strip().split(",")
        data = np.loadtxt(fh, delimiter=",", ndmin=2)
    if data.shape[1] != len(names):
        raise DriveError(f"{path}: {len(names)} header names but {data.shape[1]} columns")
    return {name: data[:, i] for i, name in enumerate(names)}
