"""The compiled loops of the drive chain's faces, over the one sample of :mod:`.step`.

The drive chain is sequential by nature — the DC bus (Meike (29)-(32)) carries
its state from sample to sample and its chopper has hysteresis — so its loops
are compiled with numba instead of being spread over many numpy passes. The
arithmetic of a sample is not written here: every loop calls the stage
functions of :mod:`energy_sim.drive.step` (inlined).

* :func:`run_trace` — the whole trace of one robot, every signal per sample
  (``simulate_drive``);
* :func:`run_bus` — the DC bus alone over a given inverter power (``simulate_dc_bus``);
* :func:`step_bank` — one streaming step of several robots at once (``DriveBank``).

The period kernel (energy sums of a production period) runs the same stage
functions; it lives above the drive, in :mod:`energy_sim.period.kernel`.
Records: :class:`TraceRows` (the per-sample outputs of :func:`run_trace`) and
:class:`Averages` (how Meike (22)/(33)'s average currents are formed).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import types
from numba.experimental import structref

from energy_sim.drive.step import (
    BusConsts,
    DriveConsts,
    GridConsts,
    axis_at,
    axis_sample,
    bus_signals,
    bus_step,
    fan_terms,
    grid_sample,
    inverter_fan,
)
from energy_sim.jit import njit

#: Averages of Meike (22)/(33): fixed values, the whole trace's (time-weighted) means,
#: or causal running means.
AVG_FIXED, AVG_RUN, AVG_RUNNING = 0, 1, 2
#: Rows of the per-sample robot signals (``TraceRows.robot``), in the order of
#: :class:`energy_sim.drive.chain.PowerTrace`.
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
#: Rows of the per-sample, per-axis signals (``TraceRows.axis``).
AXIS_FIELDS = (
    "I_ph",
    "P_m",
    "P_Cu",
    "P_Fe",
    "P_mel",
    "P_add",
    "P_inv_loss",
    "tau_m",
    "omega_m",
)
_P_AC, _P_REC, _P_RL, _P_DC, _P_C, _P_D, _P_INV, _P_BR, _P_CAB = range(9)
_U_DC, _U_C, _W_C, _I_DC, _G_D, _I_DC_AVG = range(9, 15)


class Averages(NamedTuple):
    """How the average currents of Meike (22)/(33) are formed in a loop."""

    mode: int  #: AVG_FIXED, AVG_RUN or AVG_RUNNING
    uniform: bool  #: running and whole-trace means weight samples equally (else by Δt)
    I_ph: np.ndarray  #: (n,) fixed mean |I_ph| [A] (AVG_FIXED)
    I_dc: float  #: fixed mean rectifier current [A] (AVG_FIXED)


class TraceRows(NamedTuple):
    """Per-sample outputs (for one robot: N samples; for a bank: N robots).

    The whole trace's are as small as its signals allow (a fresh trace's pages are
    faulted in at every call, a cost of the same order as its arithmetic): the brake
    states are its input, and the average currents are one row unless running.
    """

    robot: np.ndarray  #: (15, N) of :data:`TRACE_FIELDS`
    axis: np.ndarray  #: (9, N, n) of :data:`AXIS_FIELDS`
    I_avg: np.ndarray  #: (N, n) average |I_ph| of (22) per sample [A], or (1, n) if fixed
    gamma_br: np.ndarray  #: (N,) int8 brake states (the whole trace's input, a bank's output)


@njit(cache=True, inline="always")
def _record_axis(a_out, j, i, ax) -> None:
    a_out[0, j, i] = ax.I_ph
    a_out[1, j, i] = ax.P_m
    a_out[2, j, i] = ax.P_Cu
    a_out[3, j, i] = ax.P_Fe
    a_out[4, j, i] = ax.P_mel
    a_out[5, j, i] = ax.P_add
    a_out[6, j, i] = ax.P_inv_loss
    a_out[7, j, i] = ax.tau_m
    a_out[8, j, i] = ax.omega_m


@njit(cache=True, inline="always")
def _record_bus(s_out, j, step, on, b: BusConsts) -> float:
    """The bus signals of sample j into ``s_out``; ``step``: (S, m, E before, Δt, γ_D, P_D,
    P_dc, P_inv) of :func:`bus_step`; returns I_dc [A]."""
    S, m, E_prev, h, gD, P_D, P_dc, P_inv = step
    I_dc = P_dc / b.U_d
    U_dc, U_C, W = bus_signals(S, m, I_dc, b)
    s_out[_P_DC, j] = P_dc
    s_out[_P_C, j] = (E_prev - (S - m)) / h  # Meike (30)
    s_out[_P_D, j] = P_D
    s_out[_P_INV, j] = P_inv if on else 0.0
    s_out[_U_DC, j] = U_dc
    s_out[_U_C, j] = U_C
    s_out[_W_C, j] = W
    s_out[_I_DC, j] = I_dc
    s_out[_G_D, j] = gD
    return I_dc


@njit(cache=True, inline="always")
def _record_grid(s_out, j, on, I_dc_avg, g: GridConsts) -> None:
    """Meike (33)-(34) of sample j from its recorded P_dc, into ``s_out``."""
    _, P_rl, P_rec, P_b, P_ac = grid_sample(s_out[_P_DC, j], on, I_dc_avg, g)
    s_out[_P_AC, j] = P_ac
    s_out[_P_REC, j] = P_rec
    s_out[_P_RL, j] = P_rl
    s_out[_P_BR, j] = P_b
    s_out[_P_CAB, j] = g.P_cab
    s_out[_I_DC_AVG, j] = I_dc_avg


@njit(cache=True)
def _mean_currents(tau, on, dt, uniform, table) -> np.ndarray:
    """The whole trace's mean |I_ph| per axis (drives off counting as zero) [A]."""
    N, n = tau.shape
    out = np.zeros(n)
    total = 0.0
    for j in range(N):
        total += 1.0 if uniform else dt[j]
    inv_k_t = np.array([axis_at(table, i).inv_k_t for i in range(n)])
    for j in range(N):  # samples outermost: one pass over the (N, n) torques
        if on[j]:
            wgt = 1.0 if uniform else dt[j]
            for i in range(n):
                out[i] += abs(tau[j, i] * inv_k_t[i]) * wgt
    for i in range(n):
        out[i] /= total
    return out


@njit(cache=True)
def run_trace(tau, omega, on, dt, c: DriveConsts, avg: Averages, state, rows: TraceRows):
    """The whole drive chain of one robot, every signal per sample, Meike (12)-(34).

    tau, omega (N, n) motor torque [N·m] and speed [rad/s]; on (N,) brakes open;
    dt (N,) steps [s]; ``state`` the bus start (S, m, γ_D). Writes ``rows``;
    returns the end state (S, m, γ_D) and the mean rectifier current used [A].

    One pass over the samples (a sample's axes in axis order, then its DC bus,
    which needs the sample's P_inv at once), then one for the grid (the
    rectifier's average current of (33) may be the whole trace's).
    """
    N, n = tau.shape
    table = c.axes
    running = avg.mode == AVG_RUNNING
    I_avg = _mean_currents(tau, on, dt, avg.uniform, table) if avg.mode == AVG_RUN else avg.I_ph
    fan = fan_terms(table, I_avg)
    I_sum = np.zeros(n)
    S, m, gD = state
    s_out, a_out, I_out = rows.robot, rows.axis, rows.I_avg
    Idc_sum = 0.0
    count = 0.0
    for j in range(N):
        h = dt[j]
        wgt = 1.0 if avg.uniform else h
        count += wgt
        P_inv = 0.0
        for i in range(n):
            a = axis_at(table, i)
            if running:
                if on[j]:  # the drives off count as zero current
                    I_sum[i] += abs(tau[j, i] * a.inv_k_t) * wgt
                I_now = I_sum[i] / count
                f = inverter_fan(I_now, a)
            else:
                I_now = I_avg[i]
                f = fan[i]
            ax = axis_sample(tau[j, i], omega[j, i], on[j], f, a)
            P_inv += ax.P_mel + ax.P_inv_loss  # Meike (23)
            _record_axis(a_out, j, i, ax)
            if running:
                I_out[j, i] = I_now
        E_prev = S - m
        S, m, gD, P_D, P_dc = bus_step(S, m, gD, P_inv, h, on[j], c.bus)
        I_dc = _record_bus(s_out, j, (S, m, E_prev, h, gD, P_D, P_dc, P_inv), on[j], c.bus)
        if running:
            Idc_sum += I_dc * wgt
            s_out[_I_DC_AVG, j] = Idc_sum / count
    if not running:
        I_out[0, :] = I_avg
    I_dc_avg = avg.I_dc
    if avg.mode == AVG_RUN:  # the whole trace's mean I_dc, for the rectifier's fan term
        for j in range(N):
            Idc_sum += s_out[_I_DC, j] * (1.0 if avg.uniform else dt[j])
        I_dc_avg = Idc_sum / count
    for j in range(N):  # Meike (33)-(34): rectifier losses and the grid
        now = s_out[_I_DC_AVG, j] if running else I_dc_avg
        _record_grid(s_out, j, on[j], now, c.grid)
    return S, m, gD, I_dc_avg


@njit(cache=True)
def run_bus(P, on, dt, b: BusConsts, state, s_out):
    """The DC bus alone over inverter power ``P`` (N,) [W]: writes s_out (7, N) = P_inv,
    P_D, P_dc, P_C, E, γ_D, U_C per sample; returns the end state (S, m, γ_D)."""
    S, m, gD = state
    for j in range(P.shape[0]):
        h = dt[j]
        E_prev = S - m
        p = P[j] if on[j] else 0.0
        S, m, gD, P_D, P_dc = bus_step(S, m, gD, p, h, on[j], b)
        s_out[0, j] = p
        s_out[1, j] = P_D
        s_out[2, j] = P_dc
        s_out[3, j] = (E_prev - (S - m)) / h  # Meike (30)
        s_out[4, j] = S - m
        s_out[5, j] = gD
        s_out[6, j] = bus_signals(S, m, 0.0, b)[1]
    return S, m, gD


class BankState(NamedTuple):
    """What a :func:`step_bank` carries from step to step, per robot (R,) / (R, n)."""

    S: np.ndarray  #: (R,) Lindley running sum [J]
    m: np.ndarray  #: (R,) its running minimum [J]
    gamma_D: np.ndarray  #: (R,) chopper state (int64)
    I_sum: np.ndarray  #: (R, n) running sum of |I_ph| [A] (running averages)
    Idc_sum: np.ndarray  #: (R,) running sum of I_dc [A]
    steps: np.ndarray  #: (1,) steps taken, this one included


class BankAverages(NamedTuple):
    """The average currents of a bank: running means, or fixed values per robot."""

    running: bool
    I_ph: np.ndarray  #: (R, n) fixed mean |I_ph| [A] (unused if running)
    I_dc: np.ndarray  #: (R,) fixed mean rectifier current [A] (unused if running)


@structref.register
class BankType(types.StructRef):
    """The numba type of :class:`Bank`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class Bank(structref.StructRefProxy):
    """R robots' drive chains as :func:`step_bank` reads them (a numba structref: one
    object to pass at every step, whatever its contents).

    Fields: ``axes`` (R, n, len(AXIS_CONSTS)) the robots' per-axis tables, ``bus``
    and ``grid`` one :class:`~energy_sim.drive.step.BusConsts` /
    :class:`~energy_sim.drive.step.GridConsts` per robot (tuples), ``avg``
    (:class:`BankAverages`), ``state`` (:class:`BankState`, updated in place).
    """

    def __new__(cls, axes, bus, grid, avg, state):
        return structref.StructRefProxy.__new__(cls, axes, bus, grid, avg, state)


structref.define_proxy(Bank, BankType, ["axes", "bus", "grid", "avg", "state"])


@njit(cache=True)
def step_bank(tau, omega, on, h, bank, rows: TraceRows) -> None:
    """One streaming step Δt = ``h`` of R robots at once (the bank's state updated in place).

    tau, omega (R, n) motor torque [N·m] and speed [rad/s]; on (R,) brakes open.
    Writes ``rows``, one column per robot (``robot`` (15, R), ``axis`` (9, R, n), ``I_avg``
    (R, n), ``gamma_br`` (R,)).
    """
    R, n = tau.shape
    st, avg, axes = bank.state, bank.avg, bank.axes
    st.steps[0] += 1.0
    count = st.steps[0]
    for r in range(R):
        P_inv = 0.0
        table = axes[r]
        for i in range(n):
            a = axis_at(table, i)
            t = tau[r, i]
            if avg.running and on[r]:
                st.I_sum[r, i] += abs(t * a.inv_k_t)
            I_now = st.I_sum[r, i] / count if avg.running else avg.I_ph[r, i]
            ax = axis_sample(t, omega[r, i], on[r], inverter_fan(I_now, a), a)
            P_inv += ax.P_mel + ax.P_inv_loss  # Meike (23)
            _record_axis(rows.axis, r, i, ax)
            rows.I_avg[r, i] = I_now
        rows.gamma_br[r] = 1 if on[r] else 0
        b = bank.bus[r]
        E_prev = st.S[r] - st.m[r]
        S, m, gD, P_D, P_dc = bus_step(st.S[r], st.m[r], st.gamma_D[r], P_inv, h, on[r], b)
        st.S[r], st.m[r], st.gamma_D[r] = S, m, gD
        I_dc = _record_bus(rows.robot, r, (S, m, E_prev, h, gD, P_D, P_dc, P_inv), on[r], b)
        if avg.running:
            st.Idc_sum[r] += I_dc
        I_dc_avg = st.Idc_sum[r] / count if avg.running else avg.I_dc[r]
        _record_grid(rows.robot, r, on[r], I_dc_avg, bank.grid[r])


@njit(cache=True)
def step_bank_many(tau, omega, on, h, bank, robot, axis, I_avg, gamma, k0: int) -> None:
    """K streaming steps of R robots, as K calls of :func:`step_bank` (the same numbers):
    tau, omega (K, R, n), on (K, R); step j writes column k0 + j of the records
    ``robot`` (15, N, R), ``axis`` (9, N, R, n), ``I_avg`` (N, R, n), ``gamma`` (N, R)."""
    for j in range(tau.shape[0]):
        k = k0 + j
        rows = TraceRows(robot[:, k], axis[:, k], I_avg[k], gamma[k])
        step_bank(tau[j], omega[j], on[j], h, bank, rows)


@njit(cache=True)
def all_finite(a, b) -> bool:
    """True if every value of the arrays ``a`` and ``b`` (any shape) is finite."""
    for x in a.ravel():
        if not math.isfinite(x):
            return False
    for x in b.ravel():
        if not math.isfinite(x):
            return False
    return True


__all__ = (
    "AVG_FIXED",
    "AVG_RUN",
    "AVG_RUNNING",
    "AXIS_FIELDS",
    "TRACE_FIELDS",
    "Averages",
    "Bank",
    "BankAverages",
    "BankState",
    "TraceRows",
    "all_finite",
    "run_bus",
    "run_trace",
    "step_bank",
    "step_bank_many",
)
