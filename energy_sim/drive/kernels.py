"""Compiled inner loops of the drive chain (numba): one implementation behind every face.

The drive chain is sequential by nature — the DC bus (Meike (29)-(32)) carries
its state from sample to sample and its chopper has hysteresis — so its loop is
compiled with numba instead of being spread over many numpy passes. Each
function below is the per-sample arithmetic of one stage, written once and
inlined into every loop:

* :func:`axis_power` — one motor, Meike (16)-(21) with P_add = k·|P_mel|;
* :func:`inverter_loss` — one inverter, Meike (22);
* :func:`bus_step` — the DC bus on its Lindley state (S, m), Meike (29)-(32)
  with the reconstructed (25) (docs/derivations.md);
* :func:`rectifier_loss` — Meike (33) with the law of (22).

The loops: :func:`run_trace` (whole trace, every signal per sample, for
``simulate_drive``), :func:`run_bus` (the bus alone), :func:`sums_split` and
:func:`sums_hold` (energies only, loads from a MuJoCo split at override β or a
constant holding load — the fast cell period), :func:`sums_merge` (two start
states side by side until their trajectories meet — the periodic steady state)
and :func:`step_bank` (one streaming step of several robots at once). At the
end, the fused fast period of ``CellRobot.energy``: :func:`period_sums` (move
home, wait and periodic state in one call) on :func:`sums_split_scaled`
(vectorised axes), :func:`sums_hold_fast` and :func:`wait_nodes` — the numbers
of the stage kernels bit for bit.
Operation order follows the earlier numpy implementation, so the whole-trace
results are the same to the last bit on the tested cases.

Constant layouts: per-axis rows ``K[i, :]`` (:data:`AXIS_FIELDS`), bus ``B``
(:data:`BUS_FIELDS`), rectifier ``Q`` (:data:`RECT_FIELDS`).
"""

from __future__ import annotations

import math
import sys

import numpy as np


def _import_numba():
    """numba, imported without its optional ``.numba_config.yaml`` support.

    numba reads such a file from the *current working directory* if PyYAML is
    installed; a stray file there could change how these kernels compile, and
    the import would pull PyYAML into the physics layer. Hiding PyYAML during
    the import switches that feature off (``NUMBA_*`` environment variables
    still work).
    """
    if "numba" in sys.modules or "yaml" in sys.modules:
        import numba

        return numba
    sys.modules["yaml"] = None  # type: ignore[assignment]  # `import yaml` raises ImportError
    try:
        import numba
    finally:
        del sys.modules["yaml"]
    return numba


njit = _import_numba().njit

#: Columns of the per-axis constant array K (n, 10).
AXIS_FIELDS = (
    "k_t",
    "3R_s",
    "P_Fe_N/omega_N",
    "k_add",
    "P_inv_N*k/I_N^2",
    "P_inv_N*(1-k)",
    "I_inv_N",
    "1/k_t",
    "1/(1-k_add)",
    "1/(1+k_add)",
)
K_KT, K_R3, K_FE, K_KADD, K_INV_SQ, K_INV_FAN, K_INV_IN, K_RKT, K_MOT, K_GEN = range(10)
#: Entries of the bus constant array B (7,).
BUS_FIELDS = ("W_d", "E_on", "E_off", "kD", "C", "U_d", "rip")
B_WD, B_EON, B_EOFF, B_KD, B_C, B_UD, B_RIP = range(7)
#: Entries of the rectifier constant array Q (4,).
RECT_FIELDS = ("P_rec_N*k/I_N^2", "P_rec_N*(1-k)", "I_rec_N", "U_d")
Q_SQ, Q_FAN, Q_IN, Q_UD = range(4)
#: Indices of the energy sums [J] (and times [s]) that the ``sums_*`` loops accumulate.
SUM_FIELDS = (
    "E_ac",
    "E_mech_net",
    "E_Cu",
    "E_Fe",
    "E_add",
    "E_inv_loss",
    "E_rec_loss",
    "E_D",
    "E_br",
    "E_cab",
    "E_mel",
    "E_dc",
    "t_on",
    "t",
)
(S_AC, S_MECH, S_CU, S_FE, S_ADD, S_INV, S_REC, S_D, S_BR, S_CAB, S_MEL, S_DC, S_TON, S_T) = range(
    len(SUM_FIELDS)
)
N_SUMS = len(SUM_FIELDS)

#: energy tolerance [J] of the U_off comparison: a chopper step that ends exactly at
#: U_off must read as "off" despite rounding.
E_TOL_J = 1e-9
#: Joint speed [rad/s] below which Coulomb friction is zero (as dynamics.friction).
REST = 1e-9


@njit(cache=True, inline="always")
def axis_power(t: float, w: float, K: np.ndarray, i: int):
    """Motor i at torque ``t`` [N·m], speed ``w`` [rad/s]: (I_ph, P_m, P_Cu, P_Fe, P_mel, P_add)."""
    current = t * K[i, K_RKT]  # Meike (16), I = τ/k_t
    P_m = t * w  # Meike (6)
    P_cu = current * current * K[i, K_R3]  # Meike (18)
    P_fe = abs(w) * K[i, K_FE]  # Meike (19)
    s = P_m + P_cu
    s = s + P_fe
    # Meike (21) with P_add = k·|P_mel|: S/(1 − k) motoring, S/(1 + k) braking (both
    # factors loaded first: a select of two values, which vectorises)
    k_mot, k_gen = K[i, K_MOT], K[i, K_GEN]
    P_mel = s * (k_mot if s > 0.0 else k_gen)
    P_add = abs(P_mel) * K[i, K_KADD]  # Meike (20)
    return current, P_m, P_cu, P_fe, P_mel, P_add


@njit(cache=True, inline="always")
def inverter_fan(I_avg: float, K: np.ndarray, i: int) -> float:
    """The average-current part of Meike (22): P_N·(1 − k)·|I_avg|/I_N [W]."""
    return K[i, K_INV_FAN] * abs(I_avg) / K[i, K_INV_IN]


@njit(cache=True, inline="always")
def inverter_loss(current: float, fan: float, K: np.ndarray, i: int) -> float:
    """Meike (22): P_N·k·I²/I_N² + the fan part ``fan`` (:func:`inverter_fan`) [W]."""
    return current * current * K[i, K_INV_SQ] + fan


@njit(cache=True)
def fan_terms(K: np.ndarray, I_avg: np.ndarray) -> np.ndarray:
    """:func:`inverter_fan` of every axis for fixed average currents (n,)."""
    n = K.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = inverter_fan(I_avg[i], K, i)
    return out


@njit(cache=True, inline="always")
def rectifier_loss(I_dc: float, I_dc_avg: float, Q: np.ndarray) -> float:
    """Meike (33) with the law of (22) [W]."""
    return I_dc * I_dc * Q[Q_SQ] + Q[Q_FAN] * abs(I_dc_avg) / Q[Q_IN]


@njit(cache=True, inline="always")
def bus_step(S: float, m: float, gD: int, P: float, h: float, on: bool, B: np.ndarray):
    """One step Δt = ``h`` of the DC bus with load ``P`` = P_inv [W]: returns (S, m, γ_D, P_D).

    The capacitor's excess energy above U_dc,d is E = S − m (Lindley form). With
    the drives off the bus is isolated (no load, chopper off). The chopper
    decides on the previous voltage (31) and drains at most to U_off (32).
    """
    if on and (gD == 1 or S - m >= B[B_EON]):
        E = S - m
        if E >= B[B_EON]:
            gD = 1
        elif E <= B[B_EOFF] + E_TOL_J:
            gD = 0
    else:
        gD = 0
    if not on:
        P = 0.0
    if gD == 1:
        P_D = B[B_KD] * (B[B_WD] + (S - m))  # Meike (32), U² = 2·W_C/C
        lim = max((S - m) - P * h - B[B_EOFF], 0.0) / h
        if lim < P_D:
            P_D = lim
        S = S + -((P + P_D) * h)  # Meike (29)
    else:
        P_D = 0.0
        S = S + -(P * h)
    if S < m:
        m = S
    return S, m, gD, P_D


#: Averages of Meike (22)/(33) in :func:`run_trace`: fixed values, the whole trace's
#: (time-weighted) means, or causal running means.
AVG_FIXED, AVG_RUN, AVG_RUNNING = 0, 1, 2
#: Rows of the per-sample output of :func:`run_trace`.
TRACE_FIELDS = (
    "P_ac",
    "P_rec",
    "P_rec_loss",
    "P_dc",
    "P_C",
    "P_D",
    "P_inv",
    "P_br",
    "P_cab",
    "U_dc",
    "U_C",
    "W_C",
    "I_dc",
    "gamma_D",
    "I_dc_avg",
)


@njit(cache=True)
def run_trace(
    tau,
    omega,
    on,
    dt,
    K,
    I_fixed,
    Idc_fixed,
    mode,
    uniform,
    B,
    Q,
    P_br,
    P_cab,
    S,
    m,
    gD,
    a_out,
    s_out,
    I_out,
):
    """The whole drive chain of one robot, every signal per sample, Meike (12)-(34).

    tau, omega (N, n); on (N,) bool; dt (N,). Averages of (22)/(33) by ``mode``
    (AVG_FIXED: I_fixed (n,), Idc_fixed; AVG_RUN: time-weighted means over the
    trace; AVG_RUNNING: causal means, weights 1 if ``uniform`` else Δt). Writes
    a_out (9, N, n): I_ph, P_m, P_Cu, P_Fe, P_mel, P_add, P_inv_loss, τ_m, ω_m
    (gated); s_out (15, N): :data:`TRACE_FIELDS`; I_out (N, n) the running
    averages (only written in AVG_RUNNING). Returns (S, m, γ_D, I_avg (n,), I_dc_avg).
    """
    N, n = tau.shape
    I_avg_run = np.empty(n)
    if mode == AVG_RUN:  # the whole trace's mean |I_ph|, drives off counting as zero
        total = 0.0
        for i in range(n):
            I_avg_run[i] = 0.0
        for j in range(N):
            w = 1.0 if uniform else dt[j]
            total += w
            if on[j]:
                for i in range(n):
                    I_avg_run[i] += abs(tau[j, i] * K[i, K_RKT]) * w
        for i in range(n):
            I_avg_run[i] /= total
    else:
        for i in range(n):
            I_avg_run[i] = I_fixed[i]
    fan = fan_terms(K, I_avg_run)
    sumI = np.zeros(n)
    sum_dc = 0.0
    cnt = 0.0
    for j in range(N):
        h = dt[j]
        P_inv = 0.0
        wgt = 1.0 if uniform else h
        cnt += wgt
        for i in range(n):
            if on[j]:
                t = tau[j, i]
                w = omega[j, i]
            else:  # drives off: the brake holds the arm (Meike (34))
                t = 0.0
                w = 0.0
            current, P_m, P_cu, P_fe, P_mel, P_add = axis_power(t, w, K, i)
            if mode == AVG_RUNNING:
                sumI[i] += abs(current) * wgt
                I_avg = sumI[i] / cnt
                I_out[j, i] = I_avg
                f = inverter_fan(I_avg, K, i)
            else:
                f = fan[i]
            P_il = inverter_loss(current, f, K, i) if on[j] else 0.0
            P_inv += P_mel + P_il  # Meike (23)
            a_out[0, j, i] = current
            a_out[1, j, i] = P_m
            a_out[2, j, i] = P_cu
            a_out[3, j, i] = P_fe
            a_out[4, j, i] = P_mel
            a_out[5, j, i] = P_add
            a_out[6, j, i] = P_il
            a_out[7, j, i] = t
            a_out[8, j, i] = w
        m_prev = m
        E_prev = S - m
        S, m, gD, P_D = bus_step(S, m, gD, P_inv, h, on[j], B)
        E = S - m
        P_dc = (m_prev - m) / h  # rectifier fills what the clamp adds, >= 0
        I_dc = P_dc / B[B_UD]
        U_C = math.sqrt(2.0 * (B[B_WD] + E) / B[B_C])
        s_out[3, j] = P_dc
        s_out[4, j] = (E_prev - E) / h  # Meike (30)
        s_out[5, j] = P_D
        s_out[6, j] = P_inv if on[j] else 0.0
        s_out[9, j] = U_C - I_dc * B[B_RIP]  # Meike (26)-(27), X = U_dc,d/I_dc
        s_out[10, j] = U_C
        s_out[11, j] = B[B_WD] + E
        s_out[12, j] = I_dc
        s_out[13, j] = gD
        if mode == AVG_RUNNING:
            sum_dc += I_dc * wgt
            s_out[14, j] = sum_dc / cnt
        else:
            s_out[14, j] = Idc_fixed
    I_dc_avg = Idc_fixed
    if mode == AVG_RUN:  # the whole trace's mean I_dc, for the rectifier's fan term
        total = 0.0
        acc = 0.0
        for j in range(N):
            w = 1.0 if uniform else dt[j]
            acc += s_out[12, j] * w
            total += w
        I_dc_avg = acc / total
        for j in range(N):
            s_out[14, j] = I_dc_avg
    for j in range(N):  # Meike (33)-(34): rectifier losses and the grid
        if on[j]:
            P_rec_loss = rectifier_loss(s_out[12, j], s_out[14, j], Q)
            P_b = P_br
        else:
            P_rec_loss = 0.0
            P_b = 0.0
        P_rec = s_out[3, j] + P_rec_loss
        s_out[0, j] = P_rec + P_b + P_cab
        s_out[1, j] = P_rec
        s_out[2, j] = P_rec_loss
        s_out[7, j] = P_b
        s_out[8, j] = P_cab
    return S, m, gD, I_avg_run, I_dc_avg


@njit(cache=True)
def run_bus(P, on, dt, B, S, m, gD, s_out):
    """The DC bus alone over inverter power ``P`` (N,); s_out (7, N) as in :func:`run_trace`."""
    for j in range(P.shape[0]):
        h = dt[j]
        m_prev = m
        E_prev = S - m
        p = P[j] if on[j] else 0.0
        S, m, gD, P_D = bus_step(S, m, gD, p, h, on[j], B)
        E = S - m
        s_out[0, j] = p
        s_out[1, j] = P_D
        s_out[2, j] = (m_prev - m) / h
        s_out[3, j] = (E_prev - E) / h
        s_out[4, j] = E
        s_out[5, j] = gD
        s_out[6, j] = math.sqrt(2.0 * (B[B_WD] + E) / B[B_C])
    return S, m, gD


#: Entries of the per-sample scratch array of the ``sums_*`` loops.
P_INV, E_M, E_CU, E_FE, E_ADD, E_IL, E_MEL = range(7)


@njit(cache=True, inline="always")
def _accumulate(out, h, on, P_dc, P_D, parts, Q, I_dc_avg, P_br, P_cab):
    """Add one sample's energies to ``out`` (SUM_FIELDS); ``parts`` from the axis loop."""
    if on:
        P_rec = rectifier_loss(P_dc / Q[Q_UD], I_dc_avg, Q)
        P_b = P_br
        P_m, P_cu, P_fe, P_add, P_il, P_mel = (
            parts[E_M],
            parts[E_CU],
            parts[E_FE],
            parts[E_ADD],
            parts[E_IL],
            parts[E_MEL],
        )
    else:  # drives off: only the cabinet draws (Meike (34))
        P_rec = P_b = P_m = P_cu = P_fe = P_add = P_il = P_mel = 0.0
    P_ac = P_dc + P_rec
    P_ac = P_ac + P_b + P_cab  # Meike (34)
    out[S_AC] += P_ac * h
    out[S_MECH] += P_m * h
    out[S_CU] += P_cu * h
    out[S_FE] += P_fe * h
    out[S_ADD] += P_add * h
    out[S_INV] += P_il * h
    out[S_REC] += P_rec * h
    out[S_D] += P_D * h
    out[S_BR] += P_b * h
    out[S_CAB] += P_cab * h
    out[S_MEL] += P_mel * h
    out[S_DC] += P_dc * h
    if on:
        out[S_TON] += h
    out[S_T] += h


@njit(cache=True, inline="always")
def _split_loads(tau_I, tau_g, qd, j, i, beta, Kc, Kv, G):
    """τ_m, ω_m of sample j, axis i at override β from the β = 1 split (Meike (5), (7), (37))."""
    v = beta * qd[j, i]
    sgn = 0.0 if abs(v) < REST else (1.0 if v > 0.0 else -1.0)
    f = Kc[i] * sgn + Kv[i] * v
    tau = beta * beta * tau_I[j, i] + tau_g[j, i]
    tau = tau + f
    return tau / G[i], G[i] * v


@njit(cache=True, inline="always")
def _axes(parts, i, t, w, K, fan):
    """Add axis i at torque t, speed w to the sample's ``parts`` (P_inv and the energies)."""
    current, P_m, P_cu, P_fe, P_mel, P_add = axis_power(t, w, K, i)
    P_il = inverter_loss(current, fan[i], K, i)
    parts[P_INV] += P_mel + P_il  # Meike (23)
    parts[E_M] += P_m
    parts[E_CU] += P_cu
    parts[E_FE] += P_fe
    parts[E_ADD] += P_add
    parts[E_IL] += P_il
    parts[E_MEL] += P_mel


@njit(cache=True, inline="always")
def _split_sample(parts, tau_I, tau_g, qd, j, beta, Kc, Kv, G, K, fan):
    """``parts`` of sample j with the loads at override β (all axes)."""
    parts[:] = 0.0
    for i in range(tau_I.shape[1]):
        t, w = _split_loads(tau_I, tau_g, qd, j, i, beta, Kc, Kv, G)
        _axes(parts, i, t, w, K, fan)


@njit(cache=True)
def sums_split(
    tau_I, tau_g, qd, dt, beta, Kc, Kv, G, K, I_fixed, Q, I_dc_avg, P_br, P_cab, B, S, m, gD, out
):
    """Energies (``out``, SUM_FIELDS) of samples with the drives on and loads at override β.

    The loads follow from the β = 1 split (τ_I, τ_g) and speeds ``qd`` by Meike (37);
    ``dt`` are the real (scaled) steps. Returns the final bus state (S, m, γ_D).
    """
    fan = fan_terms(K, I_fixed)
    parts = np.zeros(7)
    for j in range(tau_I.shape[0]):
        h = dt[j]
        _split_sample(parts, tau_I, tau_g, qd, j, beta, Kc, Kv, G, K, fan)
        m_prev = m
        S, m, gD, P_D = bus_step(S, m, gD, parts[P_INV], h, True, B)
        _accumulate(out, h, True, (m_prev - m) / h, P_D, parts, Q, I_dc_avg, P_br, P_cab)
    return S, m, gD


@njit(cache=True)
def sums_merge(
    tau_I,
    tau_g,
    qd,
    dt,
    beta,
    Kc,
    Kv,
    G,
    K,
    I_fixed,
    Q,
    I_dc_avg,
    P_br,
    P_cab,
    B,
    Sa,
    ma,
    ga,
    Sb,
    mb,
    gb,
    out_a,
    out_b,
):
    """:func:`sums_split` from two bus states at once until their trajectories meet.

    Returns (j, S, m, γ_D): the number of samples run (N if they never met) and
    the state of trajectory a (= b's, if they met).
    """
    N = tau_I.shape[0]
    fan = fan_terms(K, I_fixed)
    parts = np.zeros(7)
    for j in range(N):
        if Sa == Sb and ma == mb and ga == gb:
            return j, Sa, ma, ga
        h = dt[j]
        _split_sample(parts, tau_I, tau_g, qd, j, beta, Kc, Kv, G, K, fan)
        m_prev = ma
        Sa, ma, ga, P_D = bus_step(Sa, ma, ga, parts[P_INV], h, True, B)
        _accumulate(out_a, h, True, (m_prev - ma) / h, P_D, parts, Q, I_dc_avg, P_br, P_cab)
        m_prev = mb
        Sb, mb, gb, P_D = bus_step(Sb, mb, gb, parts[P_INV], h, True, B)
        _accumulate(out_b, h, True, (m_prev - mb) / h, P_D, parts, Q, I_dc_avg, P_br, P_cab)
    return N, Sa, ma, ga


@njit(cache=True)
def sums_hold(
    tau_hold, t_nodes, t_close, K, I_fixed, Q, I_dc_avg, P_br, P_cab, B, S, m, gD, out, out_off
):
    """Energies of a standstill holding torques ``tau_hold`` (n,) between the nodes ``t_nodes``.

    Row j spans [t_j, t_{j+1}); the drives are on while t_j < t_close − 1e-12
    (Meike (35)) — their energies go to ``out`` — then the brakes hold the arm
    and only P_cab is drawn (into ``out_off``). Returns the final bus state.
    """
    fan = fan_terms(K, I_fixed)
    parts = np.zeros(7)
    for i in range(tau_hold.shape[0]):
        _axes(parts, i, tau_hold[i], 0.0, K, fan)
    for j in range(t_nodes.shape[0] - 1):
        h = t_nodes[j + 1] - t_nodes[j]
        on = t_nodes[j] < t_close - 1e-12
        m_prev = m
        S, m, gD, P_D = bus_step(S, m, gD, parts[P_INV], h, on, B)
        target = out if on else out_off
        _accumulate(target, h, on, (m_prev - m) / h, P_D, parts, Q, I_dc_avg, P_br, P_cab)
    return S, m, gD


@njit(cache=True)
def step_bank(
    tau,
    omega,
    on,
    h,
    K,
    I_fixed,
    running,
    I_sum,
    count,
    B,
    Q,
    Idc_fixed,
    Idc_sum,
    P_br,
    P_cab,
    state_S,
    state_m,
    state_g,
    a_out,
    s_out,
):
    """One streaming step Δt = ``h`` of R robots at once (states updated in place).

    tau, omega (R, n); on (R,) bool; K (R, n, 10); B (R, 7); Q (R, 4); I_sum (R, n),
    Idc_sum (R,) running sums (used if ``running``; ``count`` is the number of
    steps including this one). Writes a_out (10, R, n): I_ph, P_m, P_Cu, P_Fe,
    P_mel, P_add, P_inv_loss, τ_m, ω_m, I_avg; s_out (16, R): P_ac, P_rec,
    P_rec_loss, P_dc, P_C, P_D, P_inv, P_br, P_cab, U_dc, U_C, W_C, I_dc, γ_br,
    γ_D, I_dc_avg.
    """
    R, n = tau.shape
    for r in range(R):
        Kr = K[r]
        Br = B[r]
        P_inv = 0.0
        for i in range(n):
            if on[r]:
                t = tau[r, i]
                w = omega[r, i]
            else:
                t = 0.0
                w = 0.0
            current, P_m, P_cu, P_fe, P_mel, P_add = axis_power(t, w, Kr, i)
            if running:
                I_sum[r, i] += abs(current)
                I_avg = I_sum[r, i] / count
            else:
                I_avg = I_fixed[r, i]
            P_il = inverter_loss(current, inverter_fan(I_avg, Kr, i), Kr, i) if on[r] else 0.0
            P_inv += P_mel + P_il
            a_out[0, r, i] = current
            a_out[1, r, i] = P_m
            a_out[2, r, i] = P_cu
            a_out[3, r, i] = P_fe
            a_out[4, r, i] = P_mel
            a_out[5, r, i] = P_add
            a_out[6, r, i] = P_il
            a_out[7, r, i] = t
            a_out[8, r, i] = w
            a_out[9, r, i] = I_avg
        S = state_S[r]
        m = state_m[r]
        m_prev = m
        E_prev = S - m
        S, m, gD, P_D = bus_step(S, m, state_g[r], P_inv, h, on[r], Br)
        state_S[r] = S
        state_m[r] = m
        state_g[r] = gD
        E = S - m
        W = Br[B_WD] + E
        U_C = math.sqrt(2.0 * W / Br[B_C])
        P_dc = (m_prev - m) / h
        I_dc = P_dc / Br[B_UD]
        if running:
            Idc_sum[r] += I_dc
            Idc_avg = Idc_sum[r] / count
        else:
            Idc_avg = Idc_fixed[r]
        P_rec = rectifier_loss(I_dc, Idc_avg, Q[r]) if on[r] else 0.0
        P_b = P_br[r] if on[r] else 0.0
        s_out[0, r] = P_dc + P_rec + P_b + P_cab[r]
        s_out[1, r] = P_dc + P_rec
        s_out[2, r] = P_rec
        s_out[3, r] = P_dc
        s_out[4, r] = (E_prev - E) / h
        s_out[5, r] = P_D
        s_out[6, r] = P_inv if on[r] else 0.0
        s_out[7, r] = P_b
        s_out[8, r] = P_cab[r]
        s_out[9, r] = U_C - I_dc * Br[B_RIP]
        s_out[10, r] = U_C
        s_out[11, r] = W
        s_out[12, r] = I_dc
        s_out[13, r] = 1.0 if on[r] else 0.0
        s_out[14, r] = gD
        s_out[15, r] = Idc_avg


# --- the fused fast period (CellRobot.energy) ------------------------------------------
#
# One period from a cached unchanged part: the move home at override β, the wait at
# home and the periodic fixed point of the DC bus in one compiled call
# (:func:`period_sums`). The numbers are those of sums_split / sums_hold / sums_merge
# driven stage by stage, bit for bit (tests/test_drive_kernels_period.py): the same
# per-sample functions in the same order, scheduled so that the compiler can vectorise
# the axes (docs/derivations.md §8). error_model="numpy" only drops the zero-divisor
# checks (every divisor here is a positive step, gear ratio or constant); no fastmath.

#: Samples per block of :func:`sums_split_scaled` (their powers, 8 × 256 × 8 B, stay in L1).
BLOCK = 256
#: Rows of the (5, N_SUMS) output of :func:`period_sums`: the unchanged part, the move
#: home, the wait with the brakes open, with them closed, and their sum (in that order).
ROW_PRE, ROW_HOME, ROW_HOLD, ROW_OFF, ROW_TOTAL = range(5)
#: Status of :func:`period_sums`.
PERIODIC, NOT_PERIODIC = 0, 1


@njit(cache=True, inline="always", error_model="numpy")
def split_load(tau_I, tau_g, qd, beta, K_c, K_v, G):
    """τ_m [N·m], ω_m [rad/s] of one axis at override β from its β = 1 split (scalars).

    Meike (5), (7), (37): τ_m = (β²·τ_I + τ_g + K_c·sgn(β·q̇) + K_v·β·q̇)/G and
    ω_m = G·β·q̇ (sgn = 0 below ``REST``): the β identity of
    :func:`energy_sim.dynamics.loads.at_override` + ``motor_loads`` in their
    operation order (tested equal; β² is β·β here, as in :func:`_split_loads`,
    where at_override's β**2 is a pow that is one ulp off for ~0.1 % of β).
    """
    v = beta * qd
    sgn = 0.0 if abs(v) < REST else (1.0 if v > 0.0 else -1.0)
    f = K_c * sgn + K_v * v
    tau = beta * beta * tau_I + tau_g
    tau = tau + f
    return tau / G, G * v


@njit(cache=True, inline="always")
def _linspace(start, stop, num, out, offset):
    """``np.linspace(start, stop, num)`` (num >= 2), its arithmetic, into ``out[offset:]``."""
    div = num - 1
    delta = stop - start
    step = delta / div
    for k in range(num):
        if step == 0.0:  # numpy's branch for a denormal step
            out[offset + k] = (k / div) * delta + start
        else:
            out[offset + k] = k * step + start
    out[offset + num - 1] = stop


@njit(cache=True)
def wait_nodes(t0, t1, dt_s, coarse_dt_s, settle_s, extra):
    """``standstill_nodes(t0, t1, dt_s, coarse, (extra,))`` of energy_sim.motion.program.

    The compiled twin (tested equal): ``dt_s`` for the first ``settle_s``
    (``SETTLE_S``), then steps <= ``coarse_dt_s`` (<= 0: None, ``dt_s``
    throughout); ``extra`` (a brake closing) becomes a node if inside (t0, t1)
    and not within 1e-12 s of one. Returns the nodes [s] (M,).
    """
    if t1 <= t0:
        out = np.empty(1)
        out[0] = t0
        return out
    duration = t1 - t0
    if coarse_dt_s <= 0.0 or coarse_dt_s <= dt_s or duration <= settle_s:
        n1 = 0
        n2 = max(1, math.ceil(duration / dt_s - 1e-9))
    else:
        n1 = max(1, math.ceil(settle_s / dt_s - 1e-9))
        n2 = max(1, math.ceil((duration - settle_s) / coarse_dt_s - 1e-9))
    n = n1 + n2 + 1
    nodes = np.empty(n + 1)
    if n1 == 0:
        _linspace(t0, t1, n2 + 1, nodes, 0)
    else:
        settled = t0 + settle_s
        _linspace(t0, settled, n1 + 1, nodes, 0)  # its last node is the next one's first
        _linspace(settled, t1, n2 + 1, nodes, n1)
    inside = t0 < extra < t1
    if inside:
        for j in range(n):
            if abs(nodes[j] - extra) <= 1e-12:
                inside = False
                break
    if not inside:
        return nodes[:n]
    j = n
    while j > 0 and nodes[j - 1] > extra:  # insert in order: np.sort of the union
        nodes[j] = nodes[j - 1]
        j -= 1
    nodes[j] = extra
    return nodes


@njit(cache=True, error_model="numpy")
def sums_split_scaled(
    tau_I,
    tau_g,
    qd,
    t_ref,
    beta,
    t_end,
    Kc,
    Kv,
    G,
    K,
    I_fixed,
    Q,
    I_dc_avg,
    P_br,
    P_cab,
    B,
    S,
    m,
    gD,
    out,
):
    """:func:`sums_split` of a move scaled by β, on transposed inputs, two passes per block.

    ``tau_I``, ``tau_g``, ``qd`` (n, N): the β = 1 split and joint speeds, one row
    per axis; ``t_ref`` (N,) their instants. The samples run at
    t = t_ref[0] + (t_ref − t_ref[0])/β (Meike (37)) until ``t_end``, the steps
    those of ``np.diff``. Per block of :data:`BLOCK` samples, pass 1 runs the
    axes (samples innermost: vectorised; the sums over the axes keep their
    order), pass 2 the DC bus sample by sample; the energies are summed in
    registers in sums_split's order. Adds to ``out`` (N_SUMS,), returns (S, m, γ_D).
    """
    n, N = tau_I.shape
    fan = fan_terms(K, I_fixed)
    t0 = t_ref[0]
    W = np.empty((8, BLOCK))  # per sample: P_inv, P_m, P_Cu, P_Fe, P_add, P_il, P_mel; Δt
    ac = mech = cu = fe = add = inv = rec = dis = br = cab = mel = dc = ton = tt = 0.0
    for j0 in range(0, N, BLOCK):
        nb = min(BLOCK, N - j0)
        for b in range(nb):  # unsigned indices: no wraparound, no gathers
            j = np.uint64(j0 + b)
            t_a = t0 + (t_ref[j] - t0) / beta
            t_b = t0 + (t_ref[j + np.uint64(1)] - t0) / beta if j0 + b + 1 < N else t_end
            W[7, b] = t_b - t_a
            for k in range(7):
                W[k, b] = 0.0
        for i in range(n):  # pass 1: the axes
            for b in range(nb):
                j = np.uint64(j0 + b)
                t, w = split_load(tau_I[i, j], tau_g[i, j], qd[i, j], beta, Kc[i], Kv[i], G[i])
                current, P_m, P_cu, P_fe, P_mel, P_add = axis_power(t, w, K, i)
                P_il = inverter_loss(current, fan[i], K, i)
                W[0, b] += P_mel + P_il  # Meike (23)
                W[1, b] += P_m
                W[2, b] += P_cu
                W[3, b] += P_fe
                W[4, b] += P_add
                W[5, b] += P_il
                W[6, b] += P_mel
        for b in range(nb):  # pass 2: the DC bus and the grid, as _accumulate
            h = W[7, b]
            m_prev = m
            S, m, gD, P_D = bus_step(S, m, gD, W[0, b], h, True, B)
            P_dc = (m_prev - m) / h
            P_rec = rectifier_loss(P_dc / Q[Q_UD], I_dc_avg, Q)
            P_ac = P_dc + P_rec
            P_ac = P_ac + P_br + P_cab  # Meike (34)
            ac += P_ac * h
            mech += W[1, b] * h
            cu += W[2, b] * h
            fe += W[3, b] * h
            add += W[4, b] * h
            inv += W[5, b] * h
            rec += P_rec * h
            dis += P_D * h
            br += P_br * h
            cab += P_cab * h
            mel += W[6, b] * h
            dc += P_dc * h
            ton += h
            tt += h
    out[S_AC] += ac
    out[S_MECH] += mech
    out[S_CU] += cu
    out[S_FE] += fe
    out[S_ADD] += add
    out[S_INV] += inv
    out[S_REC] += rec
    out[S_D] += dis
    out[S_BR] += br
    out[S_CAB] += cab
    out[S_MEL] += mel
    out[S_DC] += dc
    out[S_TON] += ton
    out[S_T] += tt
    return S, m, gD


@njit(cache=True, error_model="numpy")
def sums_hold_fast(
    tau_hold, t_nodes, t_close, K, I_fixed, Q, I_dc_avg, P_br, P_cab, B, S, m, gD, out, out_off
):
    """:func:`sums_hold` with the energies summed in registers (bit for bit the same).

    The constant holding load's powers are summed over the axes once; each row
    then adds its energies to the drives-on or the drives-off sums, in sums_hold's
    order (also the zero terms of a row with the drives off).
    """
    fan = fan_terms(K, I_fixed)
    P_inv = E_m = E_cu = E_fe = E_add = E_il = E_mel = 0.0
    for i in range(tau_hold.shape[0]):  # as _axes, into scalars
        current, P_m, P_cu, P_fe, P_mel, P_add = axis_power(tau_hold[i], 0.0, K, i)
        P_il = inverter_loss(current, fan[i], K, i)
        P_inv += P_mel + P_il  # Meike (23)
        E_m += P_m
        E_cu += P_cu
        E_fe += P_fe
        E_add += P_add
        E_il += P_il
        E_mel += P_mel
    ac = mech = cu = fe = add = inv = rec = dis = br = cab = mel = dc = ton = tt = 0.0
    ac0 = mech0 = cu0 = fe0 = add0 = inv0 = rec0 = dis0 = br0 = cab0 = mel0 = dc0 = tt0 = 0.0
    for j in range(t_nodes.shape[0] - 1):
        h = t_nodes[j + 1] - t_nodes[j]
        on = t_nodes[j] < t_close - 1e-12  # Meike (35)
        m_prev = m
        S, m, gD, P_D = bus_step(S, m, gD, P_inv, h, on, B)
        P_dc = (m_prev - m) / h
        if on:
            P_rec = rectifier_loss(P_dc / Q[Q_UD], I_dc_avg, Q)
            P_ac = P_dc + P_rec
            P_ac = P_ac + P_br + P_cab  # Meike (34)
            ac += P_ac * h
            mech += E_m * h
            cu += E_cu * h
            fe += E_fe * h
            add += E_add * h
            inv += E_il * h
            rec += P_rec * h
            dis += P_D * h
            br += P_br * h
            cab += P_cab * h
            mel += E_mel * h
            dc += P_dc * h
            ton += h
            tt += h
        else:  # drives off: only the cabinet draws (the zero terms of _accumulate kept)
            z = 0.0
            P_ac = P_dc + z
            P_ac = P_ac + z + P_cab
            ac0 += P_ac * h
            mech0 += z * h
            cu0 += z * h
            fe0 += z * h
            add0 += z * h
            inv0 += z * h
            rec0 += z * h
            dis0 += P_D * h
            br0 += z * h
            cab0 += P_cab * h
            mel0 += z * h
            dc0 += P_dc * h
            tt0 += h
    out[S_AC] += ac
    out[S_MECH] += mech
    out[S_CU] += cu
    out[S_FE] += fe
    out[S_ADD] += add
    out[S_INV] += inv
    out[S_REC] += rec
    out[S_D] += dis
    out[S_BR] += br
    out[S_CAB] += cab
    out[S_MEL] += mel
    out[S_DC] += dc
    out[S_TON] += ton
    out[S_T] += tt
    out_off[S_AC] += ac0
    out_off[S_MECH] += mech0
    out_off[S_CU] += cu0
    out_off[S_FE] += fe0
    out_off[S_ADD] += add0
    out_off[S_INV] += inv0
    out_off[S_REC] += rec0
    out_off[S_D] += dis0
    out_off[S_BR] += br0
    out_off[S_CAB] += cab0
    out_off[S_MEL] += mel0
    out_off[S_DC] += dc0
    out_off[S_T] += tt0
    return S, m, gD


@njit(cache=True, inline="always")
def _rebase(S, m, gD):
    """energy_sim.cell.period.rebase: the running sum restarted at 0 (E = S − m kept)."""
    E = S - m
    if E == 0.0 and gD == 0:
        return 0.0, 0.0, 0
    return 0.0, -E, gD


@njit(cache=True, inline="always")
def _same_charge(Sa, ma, ga, Sb, mb, gb, tol):
    """energy_sim.cell.period._same_state: the same chopper state and charge to ``tol`` [J]."""
    Ea = Sa - ma
    Eb = Sb - mb
    return ga == gb and (Ea == Eb or abs(Ea - Eb) <= tol)


@njit(cache=True)
def period_sums(
    beta,
    t_end,
    period_end,
    t_close,
    h_tau_I,
    h_tau_g,
    h_qd,
    h_t,
    p_tau_I,
    p_tau_g,
    p_qd,
    p_dt,
    tau_hold,
    dt_s,
    coarse_dt_s,
    settle_s,
    Kc,
    Kv,
    G,
    K,
    Q,
    P_br,
    P_cab,
    B,
    I_fixed,
    I_dc_avg,
    pre_sums,
    pre_S,
    pre_m,
    pre_g,
    max_passes,
    tol,
    out,
):
    """One periodic period from the cached unchanged part: sums by phase into ``out``.

    The move home (``h_*``: transposed β = 1 split (n, N_h) and instants, see
    :func:`sums_split_scaled`) runs at β from the end state (pre_S, pre_m, pre_g) of
    the unchanged part, whose sums from an idle bus are ``pre_sums``; then the
    wait at home on :func:`wait_nodes` (t_end .. period_end, brakes closing at
    ``t_close``) holding ``tau_hold`` (n,) (:func:`sums_hold`). The end state,
    rebased, is the next start: if it differs from the start (by more than
    ``tol`` J or in the chopper state), the unchanged part (``p_*``: (N_p, n)
    split at β = 1 and its steps) runs from it beside the idle-start run until
    the two meet (:func:`sums_merge`) and is corrected by the difference — or,
    if they never meet, replaced and the period iterated (at most
    ``max_passes``). This is CellRobot.energy's loop, operation for operation.

    ``out`` (5, N_SUMS): rows ROW_PRE, ROW_HOME, ROW_HOLD, ROW_OFF, ROW_TOTAL
    (= ((pre + home) + hold) + off). Returns (status, start (S, m, γ_D), end
    (S, m, γ_D)): PERIODIC, or NOT_PERIODIC after ``max_passes``.
    """
    n_sums = out.shape[1]
    N_p = p_tau_I.shape[0]
    nodes = wait_nodes(t_end, period_end, dt_s, coarse_dt_s, settle_s, t_close)
    pre = out[ROW_PRE]
    home = out[ROW_HOME]
    hold = out[ROW_HOLD]
    off = out[ROW_OFF]
    for k in range(n_sums):
        pre[k] = pre_sums[k]
    eS, em, eg = pre_S, pre_m, pre_g  # the end of the unchanged part
    sS, sm, sg = 0.0, 0.0, 0  # the start of the period: first the idle bus
    a = np.empty(n_sums)
    b = np.empty(n_sums)
    rS, rm, rg = sS, sm, sg
    status = NOT_PERIODIC
    for _ in range(max_passes):
        home[:] = 0.0
        S, m, g = sums_split_scaled(
            h_tau_I,
            h_tau_g,
            h_qd,
            h_t,
            beta,
            t_end,
            Kc,
            Kv,
            G,
            K,
            I_fixed,
            Q,
            I_dc_avg,
            P_br,
            P_cab,
            B,
            eS,
            em,
            eg,
            home,
        )
        hold[:] = 0.0
        off[:] = 0.0
        S, m, g = sums_hold_fast(
            tau_hold, nodes, t_close, K, I_fixed, Q, I_dc_avg, P_br, P_cab, B, S, m, g, hold, off
        )
        rS, rm, rg = _rebase(S, m, g)  # the end of the period, as the next start
        if _same_charge(rS, rm, rg, sS, sm, sg, tol):
            status = PERIODIC
            break
        sS, sm, sg = rS, rm, rg
        a[:] = 0.0
        b[:] = 0.0
        j, S, m, g = sums_merge(
            p_tau_I,
            p_tau_g,
            p_qd,
            p_dt,
            1.0,
            Kc,
            Kv,
            G,
            K,
            I_fixed,
            Q,
            I_dc_avg,
            P_br,
            P_cab,
            B,
            sS,
            sm,
            sg,
            0.0,
            0.0,
            0,
            a,
            b,
        )
        if j < N_p:  # merged at sample j: the rest is the cached run
            for k in range(n_sums):
                pre[k] = pre_sums[k] + (a[k] - b[k])
            status = PERIODIC
            break
        for k in range(n_sums):  # never merged: iterate the whole period
            pre[k] = a[k]
        eS, em, eg = S, m, g
    for k in range(n_sums):
        out[ROW_TOTAL, k] = pre[k] + home[k] + hold[k] + off[k]
    return status, sS, sm, sg, rS, rm, rg


@njit(cache=True)
def all_finite(a, b):
    """True if every value of the arrays ``a`` and ``b`` (any shape) is finite."""
    for x in a.ravel():
        if not math.isfinite(x):
            return False
    for x in b.ravel():
        if not math.isfinite(x):
            return False
    return True
