#!/usr/bin/env python3
"""Derive the timing numbers of ``scenarios/welding_cell.yaml`` (issue 6 calibration).

Meike Table II fixes each robot's usage t_c/t_gc (1.00, 0.48, 0.79, 0.91) and
β_min = t_h/t_ah (100, 8, 20, 38 %). Table III's O2/O3 deltas imply t_t ≈ 6 s
and a global cycle of about 43.7 s (docs/calibration.md; the ratio
(t_t − 5)/(t_t − 0.1) = 0.2/1.2 of R1 gives t_t = 5.98 s, and the O2/O3 ratios
of R3, R4 give t_gc ≈ 43.6-43.8 s). From (44)-(45):

    t_c = usage·t_gc,    t_h = β_min·(t_gc − t_c)/(1 − β_min).

Each robot's program is a list of process points with standstills; this
script finds, with Ruckig and the robot's limits,

* the A1 angle of the last process point that makes the move home last t_h
  (bisection on the synchronized move time), and
* the duration of the last process standstill that makes the program last t_c,

and prints them as they are written into the scenario. Run it after changing
a program or the limits: ``python scripts/calibrate_cell.py scenarios/welding_cell.yaml``.
"""

from __future__ import annotations

import argparse
import copy
import sys

import numpy as np

from energy_sim.exceptions import EnergySimError, ScenarioError
from energy_sim.motion.program import ProgramSpec, plan
from energy_sim.motion.trajectory import plan_ptp
from energy_sim.robot.kr210 import KR210_LIMITS, KR210_RANGE_RAD
from energy_sim.scenario import load_scenario
from energy_sim.scenario.base import read_yaml

T_GC_S = 43.7  # global cycle (Table III O2/O3 deltas, see the module docstring)
USAGE = {"R1": 1.00, "R2": 0.48, "R3": 0.79, "R4": 0.91}  # Table II
BETA_MIN = {"R1": 1.00, "R2": 0.08, "R3": 0.20, "R4": 0.38}  # Table II
T_H_LEADER_S = 2.2  # R1 (β_min = 1 for any t_h): docs/calibration.md: "about 2-2.5 s"


def targets(name: str) -> tuple[float, float]:
    """(t_c, t_h) [s] of robot ``name`` from Table II and t_gc."""
    t_c = USAGE[name] * T_GC_S
    b = BETA_MIN[name]
    t_h = T_H_LEADER_S if b >= 1.0 else b * (T_GC_S - t_c) / (1.0 - b)
    return t_c, t_h


def home_move_time(last_deg: np.ndarray, home_deg: np.ndarray) -> float:
    return plan_ptp(np.radians(last_deg), np.radians(home_deg), KR210_LIMITS).duration_s


def solve_last_a1(last_deg: list[float], home_deg: list[float], t_h: float) -> float:
    """A1 of the last process point [deg] that gives a move home of ``t_h``.

    Searched on the side of the template's A1, up to 184.9° (the joint limit is 185°);
    if even the limit gives a shorter move, the limit is returned.
    """
    side = 1.0 if last_deg[0] >= home_deg[0] else -1.0
    lo, hi = home_deg[0], side * 184.9  # move time grows with the A1 travel (limit 185°)
    q = np.array(last_deg, dtype=float)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        q[0] = mid
        if home_move_time(q, np.array(home_deg)) < t_h:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    args = ap.parse_args(argv)
    try:
        if load_scenario(args.scenario).spec.kind != "welding_cell":
            raise ScenarioError(f"{args.scenario}: kind must be welding_cell")
        data = read_yaml(args.scenario)  # validated above; the raw keys are edited below
        for name, robot in data["robots"].items():
            if name not in USAGE:
                raise ScenarioError(
                    f"{args.scenario}: robots.{name}: this script knows Meike's robots "
                    f"{', '.join(USAGE)} only"
                )
            steps = robot["program"]["steps"]
            if len(steps) < 3 or "to" not in steps[-3] or "duration_s" not in steps[-2]:
                raise ScenarioError(
                    f"{args.scenario}: robots.{name}.program.steps: must end with a ptp move, "
                    "a standstill and the move home"
                )
        _calibrate(data)
    except EnergySimError as exc:
        print(f"calibrate_cell: error: {' '.join(str(exc).split())[:1000]}", file=sys.stderr)
        return 2
    return 0


def _calibrate(data: dict) -> None:
    ranges = np.asarray(KR210_RANGE_RAD)
    print(f"t_gc = {T_GC_S} s")
    for name, robot in data["robots"].items():
        prog = copy.deepcopy(robot["program"])
        t_c, t_h = targets(name)
        poses, steps = prog["poses_deg"], prog["steps"]
        last = steps[-3]["to"]  # ... ptp last, standstill, home
        home = poses[prog.get("home_pose", "home")]
        a1 = solve_last_a1(poses[last], home, t_h)
        poses[last][0] = round(a1, 4)
        t_h_got = home_move_time(np.array(poses[last]), np.array(home))
        if BETA_MIN[name] < 1.0 and abs(t_h_got - t_h) > 1e-3:
            # the move home cannot last t_h: keep β_min exact through t_c instead
            t_c = T_GC_S - t_h_got * (1.0 / BETA_MIN[name] - 1.0)
            print(
                f"  {name}: t_h {t_h:.4f} s is out of reach (max {t_h_got:.4f} s); "
                f"t_c set to {t_c:.4f} s (usage {t_c / T_GC_S:.4f})"
            )
        steps[-2]["duration_s"] = 1.0
        p = plan(ProgramSpec.from_dict(prog), KR210_LIMITS, ranges)
        rest = t_c - (p.duration_s - 1.0)
        if rest <= 0:
            short = p.duration_s - 1.0
            print(
                f"{name}: without its last standstill the program lasts {short:.3f} s, "
                f"longer than t_c = {t_c:.3f} s: remove moves"
            )
            continue
        steps[-2]["duration_s"] = round(rest, 4)
        p = plan(ProgramSpec.from_dict(prog), KR210_LIMITS, ranges)
        tm = p.timings()
        print(
            f"{name}: pose {last!r} A1 = {a1:.4f} deg (t_h = {tm.t_h:.4f} s, target {t_h:.4f}); "
            f"last standstill {rest:.4f} s (t_c = {tm.t_c:.4f} s, target {t_c:.4f})"
        )


if __name__ == "__main__":
    sys.exit(main())
