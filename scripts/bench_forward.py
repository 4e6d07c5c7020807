"""Benchmark of the forward mode: the four-robot cell against real time (>= 20x, goal 100x).

Builds the bundled welding cell, composes its four robots in one servo-driven
MuJoCo model (:class:`energy_sim.cell.forward.CellForward`) and simulates one
production period (t_gc + t_t, strategy O1: β = 1, T_b = 20 s) at the
physics step ``--dt``:

* the **coupled loop** — ``mj_step`` then the drive chain of all four robots
  (:class:`~energy_sim.drive.recorder.RecordingBank` as the step hook) at every
  physics step;
* the **fast path** — ``mujoco.rollout`` records the steps, the whole-trace drive
  runs after them;
* the bare step loop (``mj_step`` alone, no hook) as the floor;
* the mechanics split into one 6-dof model per robot (the robots never touch), all
  four stepped by one ``mujoco.rollout`` call on ``--threads`` threads, with their
  largest differences from the composed model (not bit for bit: the composed
  model's sums run over all 24 dofs);
* the **chunked loop** (``forward_loop: chunked``, issue 24: goal 100x) — the
  composed model stepped a chunk of 1 000 steps at a time by ``mujoco.rollout``,
  the drive bank of all robots over every step of each chunk in one compiled call
  (the coupled loop's energies bit for bit) — and the same with the per-robot models
  on ``--threads`` threads (``CellForward(mechanics="split")``, <= 1e-9), as ratios
  to the bare 24-dof step loop and to the coupled loop of the same run.

It prints the simulated time over the wall time of each (the median of
``--repeats`` runs, measured in this one run), the energies of both paths (equal
to 1e-9) and of the inverse mode, and the verdicts against the targets.
Setting up (planning, feed-forward, compiling the model) is timed apart.

    python scripts/bench_forward.py [--dt 1e-3] [--repeats 3] [--strategy O1] [--threads 2]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from energy_sim.cell.forward import CellForward
from energy_sim.cell.timing import STRATEGIES
from energy_sim.drive.recorder import RecordingBank
from energy_sim.dynamics.forward import (
    CHUNK_STEPS,
    ForwardLoop,
    rollout_record,
    split_rollout_record,
)
from energy_sim.dynamics.servo import servo_ctrl
from energy_sim.scenario import build_cell, load_scenario

TARGET, GOAL = 20.0, 100.0  # times faster than real time, coupled every step
SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "welding_cell.yaml"


def inputs(forward: CellForward, betas, T_b):
    """The controls, start pose and brake states of one period, as CellForward.run builds them."""
    cell, sm = forward.cell, forward.servo
    N = len(forward.t) - 1
    ctrl = np.zeros((N + 1, sm.model.nu))
    gamma = np.zeros((N, len(cell.robots)), dtype=np.int8)
    q0 = []
    for k, robot in enumerate(cell.robots):
        period = robot.energy(betas[k], T_b[k], cell.timing)
        _, ref = forward.reference(k, betas[k])
        ctrl[:, sm.axes.actuator[k]] = servo_ctrl(
            ref.tau_ff, ref.motion.q, ref.v, sm.gains[k], robot.robot.gear
        )
        gamma[:, k] = forward.t[:-1] < period.t_close_s - 1e-12
        q0.append(ref.motion.q[0])
    return ctrl, np.array(q0), gamma


def interleaved(fns, repeats: int) -> list[tuple[float, float, object]]:
    """:func:`timed` of every function, the repeats interleaved (f1 f2 ... f1 f2 ...)."""
    wall = [[] for _ in fns]
    cpu = [[] for _ in fns]
    out: list[object] = [None] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0, c0 = time.perf_counter(), time.process_time()
            out[i] = fn()
            wall[i].append(time.perf_counter() - t0)
            cpu[i].append(time.process_time() - c0)
    return [
        (statistics.median(w), statistics.median(c), o)
        for w, c, o in zip(wall, cpu, out, strict=True)
    ]


def timed(fn, repeats: int) -> tuple[float, float, object]:
    """Median wall time and median CPU time of this process [s], and the last result."""
    wall, cpu, out = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu), out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dt", type=float, default=1e-3, help="physics step [s]")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--strategy", default="O1", choices=[s.name for s in STRATEGIES])
    parser.add_argument("--threads", type=int, default=2, help="threads of the split rollout")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    scenario = load_scenario(SCENARIO)
    cell = build_cell(scenario).cell
    strategy = next(s for s in STRATEGIES if s.name == args.strategy)
    R = len(cell.robots)
    betas = [1.0] * R  # the study's β_opt is not needed: O1-O3 run at β = 1
    if strategy.optimise_beta:
        betas = [0.5 * (1.0 + b) for b in cell.timing.beta_min]  # a scaled β inside β_valid
    T_b = [strategy.T_b_s] * R
    forward = CellForward(cell, dt_s=args.dt, placements=scenario.spec.placements())
    ctrl, q0, gamma = inputs(forward, betas, T_b)
    sm, N, h = forward.servo, len(forward.t) - 1, forward.h
    setup_s = time.perf_counter() - t0
    period = forward.period_s
    drives = [r.params.drive for r in cell.robots]
    avg = [r.fan_currents(cell.timing) for r in cell.robots]
    starts = [r.energy(betas[k], T_b[k], cell.timing).start for k, r in enumerate(cell.robots)]
    print(
        f"cell: {R} robots, {sm.model.nv} dofs, period {period:.2f} s at h = {1e3 * h:.4f} ms "
        f"({N} steps); set-up {setup_s:.1f} s (build, plan, feed-forward, compile)"
    )

    def bare():
        return ForwardLoop(sm.model, sm.axes, ctrl, q0).run()

    def coupled():
        bank = RecordingBank(drives, h, N, avg=avg, bus_states=starts)
        ForwardLoop(sm.model, sm.axes, ctrl, q0, hook=bank, gamma_br=gamma).run()
        return bank.traces()

    def fast():
        from energy_sim.drive.chain import simulate_drive

        rec = rollout_record(sm.model, sm.axes, ctrl, q0)
        return tuple(
            simulate_drive(
                drives[k],
                h,
                rec.tau_m[:N, k],
                rec.omega_m[:N, k],
                gamma[:, k],
                avg=avg[k],
                bus_state=starts[k],
            )
            for k in range(R)
        )

    models = forward.split_models()

    def chunked():
        bank = RecordingBank(drives, h, N, avg=avg, bus_states=starts)
        rollout_record(
            sm.model,
            sm.axes,
            ctrl,
            q0,
            chunk_steps=CHUNK_STEPS,
            on_chunk=bank.chunk_hook(gamma),
        )
        return bank.traces()

    def chunked_split():
        bank = RecordingBank(drives, h, N, avg=avg, bus_states=starts)
        forward._chunked(ctrl, q0, [{}] * R, bank.chunk_hook(gamma), threads=args.threads)
        return bank.traces()

    split_args = ([m.model for m in models], [m.axes for m in models], forward.split_ctrls(ctrl))

    def split():  # the mechanics alone: one rollout call for the whole period
        return split_rollout_record(*split_args, q0, nthread=args.threads, chunk_steps=N)

    coupled()  # warm-up: compiled drive kernels, caches
    chunked()
    chunked_split()
    # interleaved: each repeat runs every case once, so that all see the same machine
    # (this one's speed drifts by tens of % within a minute); medians per case
    cases = (bare, coupled, fast, split, chunked, chunked_split)
    t_bare, t_coupled, t_fast, t_split, t_chunked, t_chunked_split = interleaved(
        cases, args.repeats
    )
    E_c = [float(np.sum(tr.P_ac) * h) for tr in t_coupled[2]]
    E_f = [float(np.sum(tr.P_ac) * h) for tr in t_fast[2]]
    runs = forward.run(betas, T_b, loop="recorded")
    print(
        f"{'':<34} {'wall [s]':>9} {'x real time':>12} {'us/step':>8}   "
        f"{'CPU [s]':>8} {'x real time':>12}"
    )
    for label, (wall, cpu, _) in (
        ("mj_step loop alone (floor)", t_bare),
        ("coupled: drive hook every step", t_coupled),
        ("fast path: rollout + whole drive", t_fast),
        (f"split: 4 x 6-dof rollout, {args.threads} thr.", t_split),
        ("chunked: rollout + drive each chunk", t_chunked),
        (f"chunked, split models, {args.threads} thr.", t_chunked_split),
    ):
        print(
            f"{label:<34} {wall:>9.3f} {period / wall:>12.1f} {1e6 * wall / N:>8.1f}   "
            f"{cpu:>8.3f} {period / cpu:>12.1f}"
        )
    print(
        "(CPU: this process's CPU time; on a shared machine the wall clock also counts the "
        "other processes)"
    )
    composed = rollout_record(sm.model, sm.axes, ctrl, q0)
    q_split, tau_split = t_split[2].q[1:], t_split[2].tau_m[:N]
    print(
        f"split (mechanics only) vs composed model: max |dq| "
        f"{np.abs(q_split - composed.q[1:]).max():.1e} rad, max |dtau| "
        f"{np.abs(tau_split - composed.tau_m[:N]).max():.1e} N m"
    )
    worst = max(abs(a - b) / b for a, b in zip(E_c, E_f, strict=True))
    E_k = [float(np.sum(tr.P_ac) * h) for tr in t_chunked[2]]
    worst_k = max(abs(a - b) / b for a, b in zip(E_k, E_c, strict=True))
    E_s = [float(np.sum(tr.P_ac) * h) for tr in t_chunked_split[2]]
    worst_s = max(abs(a - b) / b for a, b in zip(E_s, E_c, strict=True))
    print(f"energies [kJ], coupled: {' '.join(f'{e / 1e3:.3f}' for e in E_c)}")
    print(f"coupled vs fast path: max relative difference {worst:.1e} (must be <= 1e-9)")
    print(f"chunked vs coupled: max relative difference {worst_k:.1e} (bit for bit: 0)")
    print(f"chunked split vs coupled: max relative difference {worst_s:.1e} (must be <= 1e-9)")
    dev = [r.tracking.energy_deviation_pct for r in runs]
    print(f"forward vs inverse mode per robot [%]: {' '.join(f'{d:+.4f}' for d in dev)}")
    ratio, ratio_cpu = period / t_coupled[0], period / t_coupled[1]
    verdict = "meets" if ratio >= TARGET else "MISSES"
    goal = "reaches" if ratio >= GOAL else "does not reach"
    print(
        f"verdict: the coupled loop runs {ratio:.1f}x real time ({ratio_cpu:.1f}x by CPU time): "
        f"{verdict} the target {TARGET:g}x, {goal} the goal {GOAL:g}x; fast path "
        f"{period / t_fast[0]:.1f}x ({period / t_fast[1]:.1f}x by CPU time); MuJoCo alone "
        f"{period / t_bare[0]:.1f}x"
    )
    for label, t_k in (("chunked loop", t_chunked), ("chunked loop, split", t_chunked_split)):
        r_k = period / t_k[0]
        print(
            f"{label}: {r_k:.1f}x real time ({period / t_k[1]:.1f}x by CPU time), "
            f"{t_bare[0] / t_k[0]:.2f}x the bare 24-dof step loop and "
            f"{t_coupled[0] / t_k[0]:.2f}x the coupled loop of this run: "
            f"{'reaches' if r_k >= GOAL else 'does not reach'} the goal {GOAL:g}x"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
