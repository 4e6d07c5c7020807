"""Process-state logs: the three signals of Meike Fig. 6 as a CSV file.

Format: UTF-8, header ``time_s,APPL_RUN,IN_HOME,STOPPED``, one row per sample,
time in seconds (strictly increasing), the bits as 0/1. The same format is
written for simulated programs (``states.csv``) and read for measured ones
(:func:`read_state_log`); :func:`energy_sim.motion.signals.timings_from_signals`
turns either into t_c, t_h and the standstills.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from energy_sim.exceptions import DataError
from energy_sim.io.atomic import atomic_file

LOG_COLUMNS = ("time_s", "APPL_RUN", "IN_HOME", "STOPPED")


class StateLog(NamedTuple):
    """Sampled process states: time [s] (N,) and three boolean signals (N,)."""

    t: np.ndarray
    APPL_RUN: np.ndarray
    IN_HOME: np.ndarray
    STOPPED: np.ndarray


def write_state_log(path: str | Path, t: np.ndarray, APPL_RUN, IN_HOME, STOPPED) -> Path:
    """Write the signals as a state-log CSV (atomically) and return its path."""
    path = Path(path)
    with atomic_file(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(LOG_COLUMNS)
        for row in zip(t, APPL_RUN, IN_HOME, STOPPED, strict=True):
            w.writerow([repr(float(row[0])), *(int(bool(x)) for x in row[1:])])
    return path


def read_state_log(path: str | Path) -> StateLog:
    """Read a measured state log; raise DataError naming the line at fault."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: state log not found")
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None or [h.strip() for h in header] != list(LOG_COLUMNS):
            raise DataError(
                f"{path}: line 1: header must be {','.join(LOG_COLUMNS)}, got {header!r}"
            )
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != 4:
                raise DataError(f"{path}: line {lineno}: expected 4 values, got {len(row)}")
            try:
                time = float(row[0])
            except ValueError:
                raise DataError(
                    f"{path}: line {lineno}: time_s = {row[0]!r} is not a number"
                ) from None
            if not math.isfinite(time):
                raise DataError(f"{path}: line {lineno}: time_s = {row[0]!r} must be finite")
            bits = []
            for name, cell in zip(LOG_COLUMNS[1:], row[1:], strict=True):
                if cell.strip() not in ("0", "1"):
                    raise DataError(f"{path}: line {lineno}: {name} = {cell!r}: must be 0 or 1")
                bits.append(cell.strip() == "1")
            if rows and time <= rows[-1][0]:
                raise DataError(
                    f"{path}: line {lineno}: time_s = {time!r} does not increase "
                    f"(previous {rows[-1][0]!r})"
                )
            rows.append((time, *bits))
    if len(rows) < 2:
        raise DataError(f"{path}: needs at least 2 samples, got {len(rows)}")
    arr = np.array(rows, dtype=float)
    return StateLog(arr[:, 0], arr[:, 1] > 0, arr[:, 2] > 0, arr[:, 3] > 0)
