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
and :func:`step_bank` (one streaming step of several robots at once).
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
    # Meike (21) with P_add = k·|P_mel|: S/(1 − k) motoring, S/(1 + k) braking
    P_mel = s * (K[i, K_MOT] if s > 0.0 else K[i, K_GEN])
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
