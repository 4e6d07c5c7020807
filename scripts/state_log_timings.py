#!/usr/bin/env python3
"""Timings of a measured process-state log (Meike Fig. 6): t_c, t_h, standstills.

The log is a CSV file with the header ``time_s,APPL_RUN,IN_HOME,STOPPED`` and
0/1 bits, e.g. exported from the robot controller or written by a
``robot_program`` run (``states.csv``). Prints the timings of the first
complete program run; bad files exit with status 2 and one line.

Usage: python scripts/state_log_timings.py LOG.csv
"""

from __future__ import annotations

import argparse
import sys

from energy_sim.exceptions import EnergySimError
from energy_sim.io.state_log import read_state_log
from energy_sim.motion.signals import timings_from_signals


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", help="state log CSV (time_s,APPL_RUN,IN_HOME,STOPPED)")
    args = ap.parse_args(argv)
    try:
        log = read_state_log(args.log)
        tm = timings_from_signals(*log, source=args.log)
    except EnergySimError as exc:
        print(f"state_log_timings: error: {exc}", file=sys.stderr)
        return 2
    print(f"t_c = {tm.t_c:.3f} s (program duration, APPL_RUN)")
    print(f"t_h = {tm.t_h:.3f} s (last move: last STOPPED fall to IN_HOME)")
    print(f"t_o = {tm.t_o:.3f} s (unchanged part, Meike (46))")
    print(f"standstills: {len(tm.standstills)}, " + ", ".join(f"{x:.3f}" for x in tm.standstills))
    return 0


if __name__ == "__main__":
    sys.exit(main())
