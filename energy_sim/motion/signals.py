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

The same function reads simulated signals and a **measured state log**
(:mod:`energy_sim.io.state_log`), so that plant measurements can replace
simulated timings.
"""

from __future__ import annotations

import numpy as np

from energy_sim.exceptions import DataError
from energy_sim.motion.program import ProgramTimings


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
