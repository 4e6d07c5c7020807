"""Process-state signals of Meike Fig. 6 and the timings derived from them.

Three bits per sample: APPL_RUN (the program runs), IN_HOME (the robot waits in
its home position), STOPPED (the robot stands still for any reason; IN_HOME
implies STOPPED). A sample's bits hold from its instant until the next sample.
From them (Meike Sec. IV-A):

* t_c — the length of the APPL_RUN block;
* t_h — from the falling edge of the last STOPPED block inside APPL_RUN to the
  rising edge of IN_HOME: the last move, from the last process point home
  (the whole program if it never stops before);
* the standstills — the STOPPED blocks inside APPL_RUN.

The same function reads simulated signals and a **measured state log**, a CSV
file with the header ``time_s,APPL_RUN,IN_HOME,STOPPED`` and 0/1 bits, so that
plant measurements can replace simulated timings.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from energy_sim.exceptions import DataError
from energy_sim.output import atomic_file
from energy_sim.program import ProgramTimings

LOG_COLUMNS = ("time_s", "APPL_RUN", "IN_HOME", "STOPPED")


class StateLog(NamedTuple):
    """Sampled process states: time [s] (N,) and three boolean signals (N,)."""

    t: np.ndarray
    APPL_RUN: np.ndarray
    IN_HOME: np.ndarray
    STOPPED: np.ndarray


def timings_from_signals(
    t: np.ndarray,
    APPL_RUN: np.ndarray,
    IN_HOME: np.ndarray,
    STOPPED: np.ndarray,
    source: str = "signals",
) -> ProgramTimings:
    """t_c, t_h and standstills of the first program run in the signals.

    A run already active at the first sample is taken to start there (a
    simulated program starts at t = 0); a measured log should begin before
    the program starts, with APPL_RUN = 0.
    """
    t = np.asarray(t, dtype=float)
    run, home, stop = (np.asarray(x, dtype=bool) for x in (APPL_RUN, IN_HOME, STOPPED))
    if np.any(home & ~stop):
        k = int(np.flatnonzero(home & ~stop)[0])
        raise DataError(
            f"{source}: IN_HOME without STOPPED at t = {t[k]!r} s (IN_HOME implies STOPPED)"
        )
    rises = np.flatnonzero(run & ~np.concatenate([[False], run[:-1]]))
    if len(rises) == 0:
        raise DataError(f"{source}: APPL_RUN is never set: no program run in the log")
    start = int(rises[0])
    falls = np.flatnonzero(~run[start:]) + start
    if len(falls) == 0:
        raise DataError(
            f"{source}: APPL_RUN never falls after t = {t[start]!r} s: the log must cover the "
            "arrival home"
        )
    end = int(falls[0])
    homes = np.flatnonzero(home[start:]) + start
    if len(homes) == 0 or homes[0] > end:
        raise DataError(f"{source}: IN_HOME does not rise when APPL_RUN falls at t = {t[end]!r} s")
    arrival = int(homes[0])
    # STOPPED blocks inside [start, arrival)
    inside = stop[start:arrival]
    edges = np.diff(np.concatenate([[0], inside.astype(int), [0]]))
    block_start = np.flatnonzero(edges == 1) + start
    block_end = np.flatnonzero(edges == -1) + start
    standstills = tuple(float(t[e] - t[s]) for s, e in zip(block_start, block_end, strict=True))
    last_fall = int(block_end[-1]) if len(block_end) and block_end[-1] < arrival else start
    return ProgramTimings(
        t_c=float(t[end] - t[start]), t_h=float(t[arrival] - t[last_fall]), standstills=standstills
    )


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
