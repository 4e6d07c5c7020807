"""The drive chain of one robot: motor torque and speed in, grid power P_ac out.

Two faces over one implementation: :func:`simulate_drive`
evaluates a whole trace (sweeps), :class:`DriveChain` advances one step at a
time (coupling in a MuJoCo step loop or the Gymnasium env). Both call the same
per-sample functions below and the same DC-bus arithmetic, so they agree to
rounding (in practice bit for bit).

Brakes closed (γ_br = 0) means drives off (Meike (34), see docs/errata.md): the
motors, inverters, rectifier and brake coils draw nothing and the bus is held;
every gated signal in the outputs is already multiplied by γ_br, so
P_ac = P_rec + P_br + P_cab.

Average currents of (22)/(33) (a whole-run mean, unknown to a streaming step):
``avg="run"`` (whole-trace default, Meike) uses mean |I_ph| and mean I_dc over
the trace; ``avg="running"`` (streaming default) the causal mean up to each
sample; an :class:`AverageCurrents` value fixes them (e.g. the ``avg`` of a
reference run's :class:`PowerTrace`, so that the two faces agree exactly).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from energy_sim.drive.converters import load_losses
from energy_sim.drive.dc_bus import DcBus, DcBusState, simulate_dc_bus, step_array
from energy_sim.drive.motor import MotorConstants, MotorPower, motor_constants, motor_power
from energy_sim.drive.params import DriveParams
from energy_sim.exceptions import DriveError

Array = NDArray[np.float64]


class AverageCurrents(NamedTuple):
    """Average currents of Meike (22) and (33)."""

    I_ph_A: Array  #: mean |I_ph| per axis [A], shape (n,) (or (N, n) if running)
    I_dc_A: float | Array  #: mean rectifier DC current [A], scalar (or (N,) if running)


@dataclasses.dataclass(frozen=True)
class PowerTrace:
    """Power flows of one robot per sample. (N,) unless noted; per axis (N, n). Units SI.

    Gated by γ_br (zero with the brakes closed): P_rec, P_rec_loss, P_dc, P_C,
    P_D, P_inv, P_br and all per-axis signals.
    """

    t: Array  #: sample times [s]
    dt: float | Array  #: step Δt [s]: one value, or (N,) for per-sample steps
    P_ac: Array  #: grid power, >= 0 [W], Meike (34)
    P_rec: Array  #: rectifier input P_dc + P_rec,loss [W], Meike (33)
    P_rec_loss: Array  #: rectifier load-dependent losses [W], (33) with (22)
    P_dc: Array  #: rectifier output into the bus, >= 0 [W]
    P_C: Array  #: power delivered by the capacitor (< 0 charging) [W], Meike (30)
    P_D: Array  #: chopper (drain resistor) power [W], Meike (32)
    P_inv: Array  #: all inverters' input [W], Meike (23); < 0 net regeneration
    P_br: Array  #: brake coils γ_br·Σ P_brake [W], Meike (34)
    P_cab: Array  #: cabinet power [W], Meike (34)
    U_dc: Array  #: bus voltage incl. ripple dip [V], Meike (26)
    U_C: Array  #: capacitor voltage [V]
    W_C: Array  #: capacitor energy [J], Meike (29)
    I_dc: Array  #: rectifier DC current [A]
    gamma_br: NDArray[np.int8]  #: brake state, 1 = open (drives on), Meike (35)
    gamma_D: NDArray[np.int8]  #: chopper state, Meike (31)
    P_m: Array  #: (N, n) shaft power [W], Meike (6)
    P_mel: Array  #: (N, n) motor electrical input [W], Meike (21)
    P_Cu: Array  #: (N, n) copper losses [W], Meike (18)
    P_Fe: Array  #: (N, n) iron losses [W], Meike (19)
    P_add: Array  #: (N, n) additional losses [W], Meike (20)
    P_inv_loss: Array  #: (N, n) inverter load-dependent losses [W], Meike (22)
    I_ph: Array  #: (N, n) signed phase current [A], Meike (16)
    tau_m: Array  #: (N, n) motor torque as driven [N·m]: zero with the brakes closed (34)
    omega_m: Array  #: (N, n) motor speed [rad/s] (zero with the brakes closed)
    W_C0: float  #: capacitor energy before the first sample [J], Meike (28)
    avg: AverageCurrents  #: average currents used in (22)/(33)
    bus_final: DcBusState  #: bus state after the last sample

    @property
    def steps_s(self) -> Array:
        """Length of each sample's interval [s], shape (N,) (uniform or per-sample)."""
        return np.broadcast_to(np.asarray(self.dt, dtype=float), self.t.shape)

    @property
    def duration_s(self) -> float:
        """Time the trace covers [s]: the sum of its steps."""
        return float(np.sum(self.steps_s))


class DriveSample(NamedTuple):
    """One step of :class:`DriveChain`: the :class:`PowerTrace` fields as scalars / (n,)."""

    P_ac: float
    P_rec: float
    P_rec_loss: float
    P_dc: float
    P_C: float
    P_D: float
    P_inv: float
    P_br: float
    P_cab: float
    U_dc: float
    U_C: float
    W_C: float
    I_dc: float
    gamma_br: int
    gamma_D: int
    P_m: Array
    P_mel: Array
    P_Cu: Array
    P_Fe: Array
    P_add: Array
    P_inv_loss: Array
    I_ph: Array
    tau_m: Array
    omega_m: Array
    I_ph_avg: Array
    I_dc_avg: float


class _AxisConsts(NamedTuple):
    """Per-axis constants in one layout: (n,) for a step, (n, 1) for axis-major traces."""

    motor: MotorConstants
    inv_P: Array  #: P_inv,loss,N [W]
    inv_I: Array  #: I_inv,N [A]
    inv_k: Array  #: k_igbt [-]


class _Consts:
    """Per-robot constants stacked into arrays once."""

    def __init__(self, p: DriveParams) -> None:
        self.n = p.n_axes
        m = motor_constants(p.motors)
        fields = ("P_loss_N_W", "I_N_A", "k_igbt")
        inv = [np.array([getattr(i, f) for i in p.inverters]) for f in fields]
        self.row = _AxisConsts(m, *inv)
        self.col = _AxisConsts(m.columns(), *(x[:, None] for x in inv))
        r = p.rectifier
        self.rec = (r.P_loss_N_W, r.I_N_A, r.k_rec)
        self.P_br = p.P_br_W
        self.P_cab = float(p.P_cab_W)


# --- per-sample stages shared by both faces: per-axis arrays are (n,) or (n, N) --------


def _gate(tau: Array, omega: Array, on: Array | bool) -> tuple[Array, Array]:
    """The one home of the brake gating of τ_m, ω_m: drives off with the brakes closed (34)."""
    if on is True:
        return tau, omega
    return np.where(on, tau, 0.0), np.where(on, omega, 0.0)  # the brake holds the arm


def _inverters(a: _AxisConsts, mp: MotorPower, I_avg: Array, on: Array | bool) -> Array:
    loss = load_losses(a.inv_P, a.inv_I, a.inv_k, mp.I_ph, I_avg)  # Meike (22)
    return loss if on is True else np.where(on, loss, 0.0)


def _sum_axes(P: Array) -> Array:
    out = np.array(P[0], dtype=float)
    for i in range(1, P.shape[0]):
        out += P[i]  # fixed order A1 + A2 + ... for both faces
    return out


def _grid(
    c: _Consts, P_dc: Any, I_dc: Any, I_dc_avg: Any, on: Array | bool
) -> tuple[Any, Any, Any, Any]:
    P_rec_loss = np.where(on, load_losses(*c.rec, I_dc, I_dc_avg), 0.0)  # Meike (33), (22)
    P_rec = P_dc + P_rec_loss  # Meike (33)
    P_br = np.where(on, c.P_br, 0.0)
    P_ac = P_rec + P_br + c.P_cab  # Meike (34): γ_br·(P_rec + P_br) + P_cab
    return P_rec_loss, P_rec, P_br, P_ac


def _check_loads(tau_m: ArrayLike, omega_m: ArrayLike, n: int) -> tuple[Array, Array]:
    tau = np.asarray(tau_m, dtype=float)
    omega = np.asarray(omega_m, dtype=float)
    if tau.ndim != 2 or tau.shape[1] != n or omega.shape != tau.shape or tau.shape[0] == 0:
        raise DriveError(
            f"tau_m, omega_m: expected equal shapes (N >= 1, {n}), got {tau.shape} and "
            f"{omega.shape}"
        )
    if not (np.isfinite(tau).all() and np.isfinite(omega).all()):
        raise DriveError("tau_m, omega_m: contain NaN or inf")
    return tau, omega


def simulate_drive(
    params: DriveParams,
    dt_s: float | ArrayLike,
    tau_m_Nm: ArrayLike,
    omega_m_rad_s: ArrayLike,
    gamma_br: ArrayLike | None = None,
    *,
    avg: AverageCurrents | Literal["run", "running"] = "run",
    t0_s: float = 0.0,
    bus_state: DcBusState | None = None,
) -> PowerTrace:
    """Whole-trace drive chain of one robot.

    Args:
        params: the robot's :class:`DriveParams`.
        dt_s: the step Δt [s]: one value, or one per sample (N,) — sample j then
            stands for [t_j, t_j + dt_s[j]) (rectangle rule, as the recursion).
        tau_m_Nm: motor shaft torques τ_m (N, n) [N·m], Meike (5a).
        omega_m_rad_s: motor speeds ω_m (N, n) [rad/s], Meike (5b).
        gamma_br: brake state (N,) 0/1 (see :func:`brake_schedule`); default all open.
        avg: average currents of (22)/(33): "run", "running" or fixed values.
        t0_s: time of the first sample [s].
        bus_state: DC-bus start state; default Meike (28).
    """
    c = _Consts(params)
    tau, omega = _check_loads(tau_m_Nm, omega_m_rad_s, c.n)
    N = tau.shape[0]
    if gamma_br is None:
        g = np.ones(N, dtype=np.int8)
    else:
        g = np.asarray(gamma_br)
        if g.shape != (N,) or not np.isin(g, (0, 1)).all():
            raise DriveError(f"gamma_br: expected shape ({N},) of 0/1, got {g.shape}")
        g = g.astype(np.int8)
    on: Array | bool = True if g.all() else g.astype(bool)  # (N,) broadcasts over (n, N)

    steps = step_array(dt_s, N)
    uniform = steps.ndim == 0
    # Axis-major (n, N) storage: per-axis constants broadcast as contiguous rows.
    tau_T, omega_T = _gate(np.ascontiguousarray(tau.T), np.ascontiguousarray(omega.T), on)
    mp = motor_power(c.col.motor, tau_T, omega_T)  # Meike (16)-(21)
    # averages over time: plain sample means on a uniform grid, else Δt-weighted
    weight = np.ones(N) if uniform else steps
    count = np.cumsum(weight)
    if isinstance(avg, AverageCurrents):
        I_avg = np.asarray(avg.I_ph_A, dtype=float)
        I_avg = I_avg[:, None] if I_avg.shape == (c.n,) else I_avg.T
        if I_avg.shape not in ((c.n, 1), (c.n, N)):
            raise DriveError(f"avg.I_ph_A: expected shape ({c.n},) or ({N}, {c.n})")
    elif avg == "run" and uniform:
        I_avg = np.mean(np.abs(mp.I_ph), axis=1)[:, None]
    elif avg == "run":
        I_avg = (np.abs(mp.I_ph) @ weight / count[-1])[:, None]
    elif avg == "running":
        I_avg = np.cumsum(np.abs(mp.I_ph) * weight, axis=1) / count
    else:
        raise DriveError(f"avg = {avg!r}: must be 'run', 'running' or AverageCurrents")
    P_inv_loss = _inverters(c.col, mp, I_avg, on)
    P_inv = _sum_axes(mp.P_mel + P_inv_loss)  # Meike (23)

    bus = simulate_dc_bus(params.bus, steps, P_inv, enabled=g.astype(bool), state=bus_state)
    if isinstance(avg, AverageCurrents):
        I_dc_avg = np.asarray(avg.I_dc_A, dtype=float)
    elif avg == "run" and uniform:
        I_dc_avg = float(np.mean(bus.I_dc))
    elif avg == "run":
        I_dc_avg = float(bus.I_dc @ weight / count[-1])
    else:
        I_dc_avg = np.cumsum(bus.I_dc * weight) / count
    P_rec_loss, P_rec, P_br, P_ac = _grid(c, bus.P_dc, bus.I_dc, I_dc_avg, on)
    return PowerTrace(
        t=t0_s + (float(steps) * np.arange(N) if uniform else _start_times(steps)),
        dt=float(steps) if uniform else steps,
        P_ac=P_ac,
        P_rec=P_rec,
        P_rec_loss=P_rec_loss,
        P_dc=bus.P_dc,
        P_C=bus.P_C,
        P_D=bus.P_D,
        P_inv=P_inv,
        P_br=np.broadcast_to(P_br, (N,)).copy(),
        P_cab=np.full(N, c.P_cab),
        U_dc=bus.U_dc,
        U_C=bus.U_C,
        W_C=bus.W_C,
        I_dc=bus.I_dc,
        gamma_br=g,
        gamma_D=bus.gamma_D,
        P_m=mp.P_m.T,
        P_mel=mp.P_mel.T,
        P_Cu=mp.P_Cu.T,
        P_Fe=mp.P_Fe.T,
        P_add=mp.P_add.T,
        P_inv_loss=P_inv_loss.T,
        I_ph=mp.I_ph.T,
        tau_m=tau_T.T,
        omega_m=omega_T.T,
        W_C0=bus.W_C0,
        avg=AverageCurrents(I_avg[:, 0] if I_avg.shape[1] == 1 else I_avg.T, I_dc_avg),
        bus_final=bus.final,
    )


def _start_times(steps: Array) -> Array:
    """Start instant of each sample for per-sample steps, from 0 [s]."""
    return np.concatenate(([0.0], np.cumsum(steps[:-1])))


class DriveChain:
    """Streaming drive chain (the ``step()`` face) of one robot.

    ``avg``: "running" (default) or fixed :class:`AverageCurrents`; "run" is
    unknown before the run ends and is refused. With the same inputs,
    :func:`simulate_drive` with the same ``avg`` gives the same numbers.
    """

    def __init__(
        self,
        params: DriveParams,
        dt_s: float,
        *,
        avg: AverageCurrents | Literal["running"] = "running",
        bus_state: DcBusState | None = None,
    ) -> None:
        if not isinstance(avg, AverageCurrents) and avg != "running":
            raise DriveError(
                f"avg = {avg!r}: a streaming step() cannot know the whole-run mean; pass "
                "'running' or AverageCurrents (e.g. PowerTrace.avg of a reference run)"
            )
        self._c = _Consts(params)
        if isinstance(avg, AverageCurrents) and np.shape(avg.I_ph_A) != (self._c.n,):
            raise DriveError(
                f"avg.I_ph_A: a step() needs fixed values of shape ({self._c.n},), "
                f"got {np.shape(avg.I_ph_A)}"
            )
        self._avg = avg
        self.dt = float(dt_s)
        self._bus = DcBus(params.bus, dt_s, state=bus_state)
        self._W_C0 = self._bus.W_C_J
        self._count = 0
        self._sum_I = np.zeros(self._c.n)
        self._sum_dc = 0.0

    def step(self, tau_m_Nm: ArrayLike, omega_m_rad_s: ArrayLike, gamma_br: int = 1) -> DriveSample:
        """Advance one Δt with motor torques (n,) [N·m] and speeds (n,) [rad/s]."""
        c = self._c
        tau = np.asarray(tau_m_Nm, dtype=float)
        omega = np.asarray(omega_m_rad_s, dtype=float)
        if tau.shape != (c.n,) or omega.shape != (c.n,):
            raise DriveError(f"tau_m, omega_m: expected shape ({c.n},), got {tau.shape}")
        if gamma_br not in (0, 1):
            raise DriveError(f"gamma_br = {gamma_br!r}: must be 0 or 1")
        on: bool = bool(gamma_br)
        tau, omega = _gate(tau, omega, on)
        mp = motor_power(c.row.motor, tau, omega)  # Meike (16)-(21)
        self._count += 1
        if isinstance(self._avg, AverageCurrents):
            I_avg = np.asarray(self._avg.I_ph_A, dtype=float)
        else:
            self._sum_I += np.abs(mp.I_ph)
            I_avg = self._sum_I / float(self._count)
        P_inv_loss = _inverters(c.row, mp, I_avg, on)
        P_inv = float(_sum_axes(mp.P_mel + P_inv_loss))  # Meike (23)
        b = self._bus.step(P_inv, enabled=on)
        if isinstance(self._avg, AverageCurrents):
            I_dc_avg = float(self._avg.I_dc_A)
        else:
            self._sum_dc += b.I_dc
            I_dc_avg = self._sum_dc / float(self._count)
        P_rec_loss, P_rec, P_br, P_ac = _grid(c, b.P_dc, b.I_dc, I_dc_avg, on)
        return DriveSample(
            float(P_ac),
            float(P_rec),
            float(P_rec_loss),
            b.P_dc,
            b.P_C,
            b.P_D,
            P_inv,
            float(P_br),
            c.P_cab,
            b.U_dc,
            b.U_C,
            b.W_C,
            b.I_dc,
            int(on),
            b.gamma_D,
            mp.P_m,
            mp.P_mel,
            mp.P_Cu,
            mp.P_Fe,
            mp.P_add,
            P_inv_loss,
            mp.I_ph,
            tau,
            omega,
            I_avg,
            I_dc_avg,
        )

    def collect(self, samples: Sequence[DriveSample], t0_s: float = 0.0) -> PowerTrace:
        """Stack the samples of one run of this chain (from its start) into a PowerTrace."""
        if not samples:
            raise DriveError("samples: need at least one DriveSample")
        col = {f: np.array([getattr(s, f) for s in samples]) for f in DriveSample._fields}
        N = len(samples)
        running = not isinstance(self._avg, AverageCurrents)
        avg = AverageCurrents(col["I_ph_avg"], col["I_dc_avg"]) if running else self._avg
        return PowerTrace(
            t=t0_s + self.dt * np.arange(N),
            dt=self.dt,
            gamma_br=col["gamma_br"].astype(np.int8),
            gamma_D=col["gamma_D"].astype(np.int8),
            W_C0=self._W_C0,
            avg=avg,
            bus_final=self._bus.state,
            **{
                f: col[f]
                for f in DriveSample._fields
                if f not in ("gamma_br", "gamma_D", "I_ph_avg", "I_dc_avg")
            },
        )
