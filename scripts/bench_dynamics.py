#!/usr/bin/env python3
"""Benchmark of the split inverse dynamics and of the β re-evaluation (issue 4).

A 60 s, 1 kHz, six-axis KR 210 program (ptp moves between random reachable
poses with standstills) is sampled once. Printed, all measured in this run:

* µs per sample of ``InverseDynamics.split`` (mujoco.batch) and of a plain
  Python loop of ``mj_inverse`` computing the same split, and their ratio
  (target: >= 2x);
* the time to get the motor loads at a new override β from the β = 1 split by
  arithmetic (Meike (37)) against recomputing them (Ruckig + sampling +
  inverse dynamics), and their ratio (target: >= 50x).

Usage: python scripts/bench_dynamics.py [--seconds 60] [--dt 0.001] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from energy_sim.dynamics import FrictionParams, InverseDynamics, inverse_dynamics_loop, motor_loads
from energy_sim.dynamics.inverse import SplitTorques
from energy_sim.dynamics.loads import at_override
from energy_sim.motion.program import Motion, ProgramSpec, plan
from energy_sim.motion.trajectory import AxisLimits
from energy_sim.robot.kr210 import (
    KR210_DRIVETRAIN,
    KR210_HOME_RAD,
    KR210_LIMITS,
    KR210_RANGE_RAD,
    compile_mjcf,
    load_kr210,
)


def _program(seconds: float, limits: AxisLimits, ranges: np.ndarray, seed: int = 7) -> ProgramSpec:
    rng = np.random.default_rng(seed)
    lo, hi = ranges[:, 0], ranges[:, 1]
    poses = {"home": np.degrees(KR210_HOME_RAD).tolist()}
    steps: list[dict] = []
    t, k = 0.0, 0
    while t < seconds - 4.0:
        name = f"p{k}"
        q = lo + (hi - lo) * rng.uniform(0.3, 0.7, 6)
        poses[name] = np.degrees(q).tolist()
        steps += [{"type": "ptp", "to": name}, {"type": "standstill", "duration_s": 0.5}]
        t += 2.5
        k += 1
    steps.append({"type": "home"})
    return ProgramSpec.from_dict({"poses_deg": poses, "steps": steps})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    model = compile_mjcf(load_kr210())
    limits = KR210_LIMITS
    ranges = np.asarray(KR210_RANGE_RAD)
    spec = _program(args.seconds, limits, ranges)
    p = plan(spec, limits, ranges)
    s = p.sample(args.dt)
    n = len(s.t)
    print(f"program: {p.duration_s:.1f} s, {len(p.segments)} segments, {n} samples, 6 axes")

    ID = InverseDynamics(model)
    best_fast = min(_time(lambda: ID.split(s.q, s.qd, s.qdd)) for _ in range(args.repeat))
    best_loop = min(
        _time(lambda: inverse_dynamics_loop(model, s.q, s.qd, s.qdd)) for _ in range(args.repeat)
    )
    fast, ref = ID.split(s.q, s.qd, s.qdd), inverse_dynamics_loop(model, s.q, s.qd, s.qdd)
    err = max(np.abs(fast.tau_I - ref.tau_I).max(), np.abs(fast.tau_g - ref.tau_g).max())
    print(f"split inverse dynamics (mujoco.batch): {best_fast / n * 1e6:7.2f} us/sample")
    print(f"plain Python loop of mj_inverse:       {best_loop / n * 1e6:7.2f} us/sample")
    print(f"  speed-up {best_loop / best_fast:.1f}x (target >= 2x); max |difference| {err:.1e} N m")

    # β re-evaluation of the move home: arithmetic from the β = 1 split vs recomputation
    G = np.asarray(KR210_DRIVETRAIN.gear_ratio)
    friction = FrictionParams((150, 150, 120, 40, 30, 15), (300, 300, 200, 40, 30, 10))
    home = s.segment == len(p.segments) - 1
    beta = 0.37

    ref_motion = Motion(*(x[home] for x in s))
    ref_split = SplitTorques(fast.tau_I[home], fast.tau_g[home])
    t_o = p.home_move_start_s

    def arithmetic():
        motion, loads = at_override(ref_motion, ref_split, friction, beta, t_o)  # Meike (37)
        return motor_loads(loads, motion.qd, G)

    def recompute():
        sb = plan(spec, limits, ranges, home_override=beta).sample(args.dt)
        sp = ID.split(sb.q, sb.qd, sb.qdd)
        return (sp.tau_I + sp.tau_g + friction.torque(sb.qd)) / G

    t_ar = min(_time(arithmetic) for _ in range(max(args.repeat, 5)))
    t_re = min(_time(recompute) for _ in range(args.repeat))
    print(f"loads at a new beta, arithmetic (Meike (37)): {t_ar * 1e3:8.3f} ms")
    print(f"loads at a new beta, recomputed:              {t_re * 1e3:8.3f} ms")
    print(f"  speed-up {t_re / t_ar:.0f}x (target >= 50x)")


def _time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
