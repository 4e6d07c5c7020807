#!/usr/bin/env python3
"""Benchmark of the cell optimisation O1-O6 (issue 6): β scaling identity vs re-running MuJoCo.

Loads ``scenarios/welding_cell.yaml`` and times, in one run:

* building the cell (one MuJoCo split of each robot's reference program);
* the whole O1-O6 study (β_opt for every robot and T_b, then the strategy
  runs) with the β scaling identity, Meike (37), on 1 and on 2 processes
  (target: <= 10 s);
* the same study done naively: every energy evaluation re-plans the program
  at β with Ruckig, re-samples it and re-runs the MuJoCo inverse dynamics.

It also checks that both give the same energies (relative difference printed).
Usage: python scripts/bench_cell.py [--scenario scenarios/welding_cell.yaml] [--skip-naive]
"""

from __future__ import annotations

import argparse
import time
import warnings

from energy_sim.cell.period import Cell, CellRobot
from energy_sim.cell.study import run_cell_study
from energy_sim.scenario import load_scenario


class NaiveCellRobot(CellRobot):
    """Same period as CellRobot, but Ruckig + sampling + MuJoCo again for every β."""

    def period(self, beta, T_b_s, cell):  # same contract as CellRobot.period
        return self.period_direct(beta, T_b_s, cell)


def build(spec, cls):
    robots = [
        cls(n, r.robot, r.program.spec, spec.dt_s, spec.standstill_dt_s)
        for n, r in spec.robots.items()
    ]
    return Cell(robots, spec.transfer_time_s)


def study(cell, spec, workers):
    t0 = time.perf_counter()
    st = run_cell_study(cell, spec.beta_grid_step, workers=workers)
    return st, time.perf_counter() - t0


def main() -> None:
    warnings.filterwarnings("ignore", message=".*DISPLAY")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/welding_cell.yaml")
    ap.add_argument("--skip-naive", action="store_true")
    args = ap.parse_args()
    spec = load_scenario(args.scenario).spec
    t0 = time.perf_counter()
    cell = build(spec, CellRobot)
    t_build = time.perf_counter() - t0
    print(
        f"cell: {len(cell.robots)} robots, t_gc = {cell.timing.t_gc_s:.2f} s, "
        f"dt = {spec.dt_s * 1e3:g} ms"
    )
    print(f"build (MuJoCo split of each reference program): {t_build:.2f} s")
    fast1, t1 = study(cell, spec, 1)
    fast2, t2 = study(cell, spec, 2)
    print(
        f"O1-O6 study, beta identity, 1 process:   {t1:6.2f} s  "
        f"({fast1.evaluations} energy evaluations, {t1 / fast1.evaluations * 1e3:.1f} ms each)"
    )
    print(f"O1-O6 study, beta identity, 2 processes: {t2:6.2f} s")
    best = min(t1, t2)
    verdict = "OK" if best + t_build <= 10 else "MISSED"
    print(f"  fastest with the build: {best + t_build:.2f} s (target <= 10 s: {verdict})")
    same = all(
        a.runs[s].E_J == b.runs[s].E_J
        for a, b in zip(fast1.robots, fast2.robots, strict=True)
        for s in a.runs
    )
    print(f"  1 and 2 processes give identical energies: {same}")
    if args.skip_naive:
        return
    naive_cell = build(spec, NaiveCellRobot)
    naive, tn = study(naive_cell, spec, 1)
    diff = max(
        abs(a.runs[s].E_J / b.runs[s].E_J - 1)
        for a, b in zip(naive.robots, fast1.robots, strict=True)
        for s in a.runs
    )
    print(
        f"O1-O6 study, naive (Ruckig + MuJoCo per beta), 1 process: {tn:6.2f} s  "
        f"({tn / naive.evaluations * 1e3:.1f} ms per evaluation)"
    )
    print(f"  speed-up of the identity: {tn / t1:.1f}x on 1 process, {tn / t2:.1f}x with 2")
    print(f"  max relative energy difference naive vs identity: {diff:.1e}")


if __name__ == "__main__":
    main()
