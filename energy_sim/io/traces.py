"""Trace files: one columnar CSV per robot and run, written atomically.

Format: UTF-8, comma-separated, one header row of column names, then one row
per sample; no comment lines, no index column. The columns, their names and
units are those of :func:`energy_sim.robot.columns.trace_columns`. The file
appears complete or not at all (:func:`energy_sim.io.atomic.atomic_file`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from energy_sim.drive.chain import PowerTrace
from energy_sim.exceptions import DriveError
from energy_sim.io.atomic import atomic_file
from energy_sim.robot.columns import trace_columns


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
    cols = trace_columns(trace, axis_columns)
    table = np.column_stack([np.asarray(v, dtype=float) for v in cols.values()])
    with atomic_file(path, newline="\n") as fh:
        np.savetxt(fh, table, fmt=float_format, delimiter=",", header=",".join(cols), comments="")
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
