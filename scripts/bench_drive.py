"""Benchmark of the drive chain: whole trace (>= 10 M samples/s) and streaming (<= 10 us/robot).

Prints the time of :func:`energy_sim.drive.simulate_drive` on a synthetic
KR210-class cycle (60 s at 1 kHz, 6 axes, with brake closings and chopper
activity) as time samples per second, the time of a naive pure-Python loop over
the same equations measured in the same run, their ratio, a check that both
give the same energy, and the cost of one streaming step: ``DriveChain.step()``
(one robot) and ``DriveBank.step()`` (four robots at once, per robot-step).

    python scripts/bench_drive.py [--seconds 60] [--dt 1e-3] [--repeats 40]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np

from energy_sim.drive import (
    DriveBank,
    DriveChain,
    DriveParams,
    brake_schedule,
    energy_ledger,
    simulate_drive,
)
from energy_sim.drive.synthetic import synthetic_cycle

TARGET_MS = 50.0


def naive_energy(
    p: DriveParams, dt: float, tau: np.ndarray, omega: np.ndarray, gamma_br: np.ndarray
) -> float:
    """E_ac [J] from plain Python loops: Meike (16)-(34), DC bus as in docs/derivations.md."""
    N, n = tau.shape
    tau_l, omega_l, g_l = tau.tolist(), omega.tolist(), gamma_br.tolist()
    ms, invs = p.motors, p.inverters
    kt = [m.k_t_Nm_A for m in ms]
    R = [m.resistance_ohm(m.theta_C) for m in ms]
    fe = [m.P_Fe_N_W / m.omega_N_rad_s for m in ms]
    k = [m.k_eta_add for m in ms]
    I_avg = [0.0] * n  # pass 1: run-average |I_ph| of (22)
    for j in range(N):
        if g_l[j]:
            for i in range(n):
                I_avg[i] += abs(tau_l[j][i] / kt[i]) / N
    b = p.bus
    C, Ud = b.C_dc_F, b.U_dcd_V
    Wd = 0.5 * C * Ud * Ud
    W_off = 0.5 * C * b.U_off_V**2
    W, U, gD = 0.5 * C * b.U_dc0_V**2, b.U_dc0_V, 0
    P_dc = [0.0] * N
    for j in range(N):  # pass 2: motors, inverters, DC bus
        if not g_l[j]:
            gD = 0
            continue
        P_inv = 0.0
        for i in range(n):
            I = tau_l[j][i] / kt[i]
            S = tau_l[j][i] * omega_l[j][i] + 3.0 * I * I * R[i] + abs(omega_l[j][i]) * fe[i]
            P_mel = S / (1.0 - k[i]) if S >= 0 else S / (1.0 + k[i])
            inv = invs[i]
            P_inv += P_mel + inv.P_loss_N_W * (
                inv.k_igbt * I * I / inv.I_N_A**2 + (1.0 - inv.k_igbt) * I_avg[i] / inv.I_N_A
            )
        gD = 1 if U >= b.U_on_V else (0 if W <= W_off + 1e-9 else gD)
        P_D = gD * b.d_chopper * U * U / b.R_D_ohm
        P_D = min(P_D, max(W - P_inv * dt - W_off, 0.0) / dt)  # off at U_off within the step
        W_new = W - (P_inv + P_D) * dt
        if W_new < Wd:
            P_dc[j], W_new = (Wd - W_new) / dt, Wd
        W, U = W_new, math.sqrt(2.0 * W_new / C)
    r = p.rectifier
    I_dc_avg = sum(P_dc) / Ud / N
    E = 0.0
    for j in range(N):  # pass 3: rectifier, brakes, cabinet
        if g_l[j]:
            I_dc = P_dc[j] / Ud
            loss = r.P_loss_N_W * (
                r.k_rec * I_dc * I_dc / r.I_N_A**2 + (1.0 - r.k_rec) * I_dc_avg / r.I_N_A
            )
            E += (P_dc[j] + loss + p.P_br_W) * dt
        E += p.P_cab_W * dt
    return E


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--repeats", type=int, default=40)
    ap.add_argument("--T-b", type=float, default=5.0, dest="T_b")
    args = ap.parse_args(argv)

    p = DriveParams()
    load = synthetic_cycle(args.dt, args.seconds, seed=0)
    brakes = brake_schedule(load.moving, args.dt, args.T_b, dynamic_release_at_end=True)
    tau, omega, g = load.tau_m, load.omega_m, brakes.gamma_br
    N = tau.shape[0]

    t0 = time.perf_counter()
    tr = simulate_drive(p, args.dt, tau, omega, g)
    cold_ms = (time.perf_counter() - t0) * 1e3
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        tr = simulate_drive(p, args.dt, tau, omega, g)
        times.append((time.perf_counter() - t0) * 1e3)
    fast_ms = statistics.median(times)

    t0 = time.perf_counter()
    E_naive = naive_energy(p, args.dt, tau, omega, g)
    naive_ms = (time.perf_counter() - t0) * 1e3

    chain = DriveChain(p, args.dt, avg=tr.avg)
    n_step = min(N, 5000)
    chain.step(tau[0], omega[0], int(g[0]))  # compiled once before timing
    t0 = time.perf_counter()
    for j in range(n_step):
        chain.step(tau[j], omega[j], int(g[j]))
    step_us = (time.perf_counter() - t0) / n_step * 1e6
    # the streaming face of a four-robot cell: one step for all robots at once
    R = 4
    bank = DriveBank([p] * R, args.dt, avg=[tr.avg] * R)
    taus = np.stack([np.roll(tau, 997 * r, axis=0) for r in range(R)], axis=1)  # (N, R, n)
    omegas = np.stack([np.roll(omega, 997 * r, axis=0) for r in range(R)], axis=1)
    gammas = np.stack([np.roll(g, 997 * r) for r in range(R)], axis=1)
    bank.step(taus[0], omegas[0], gammas[0])
    t0 = time.perf_counter()
    for j in range(n_step):
        bank.step(taus[j], omegas[j], gammas[j])
    bank_us = (time.perf_counter() - t0) / n_step * 1e6

    led = energy_ledger(tr)
    episodes = int(np.sum(np.diff(tr.gamma_D.astype(int), prepend=0) == 1))
    print(f"trace: {args.seconds:g} s at {1 / args.dt:g} Hz, {tau.shape[1]} axes, N = {N}")
    print(
        f"  chopper: {int(tr.gamma_D.sum())} steps in {episodes} episodes; "
        f"brake closings: {brakes.n_closings}; E_ac = {led.E_ac_J / 1e3:.2f} kJ, "
        f"mean P_ac = {np.mean(tr.P_ac):.0f} W"
    )
    print(
        f"simulate_drive (whole trace): median {fast_ms:.1f} ms, min {min(times):.1f} ms, "
        f"first call {cold_ms:.1f} ms  (target <= {TARGET_MS:.0f} ms: "
        f"{'OK' if fast_ms <= TARGET_MS else 'MISSED'})"
    )
    print(f"naive pure-Python loop:       {naive_ms:.0f} ms")
    print(f"ratio naive / compiled:       {naive_ms / fast_ms:.0f}x")
    print(f"energy check: |E_naive - E_ac| / E_ac = {abs(E_naive - led.E_ac_J) / led.E_ac_J:.1e}")
    rate, best = N / (fast_ms * 1e-3), N / (min(times) * 1e-3)
    print(
        f"whole trace: {rate / 1e6:.1f} M time samples/s at the median, {best / 1e6:.1f} M/s at "
        f"the best of {args.repeats} ({tau.shape[1]} axes; target >= 10 M/s: "
        f"{'OK' if rate >= 1e7 else 'MISSED'}; this shared machine's timings vary up to 3x)"
    )
    print(f"DriveChain.step(): {step_us:.1f} us per step ({n_step} steps)")
    print(
        f"DriveBank.step() of {R} robots: {bank_us:.1f} us per step = {bank_us / R:.1f} us per "
        f"robot-step (target <= 10 us: {'OK' if bank_us / R <= 10 else 'MISSED'})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
