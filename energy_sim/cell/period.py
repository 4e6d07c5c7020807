"""Energy of each robot of the cell over one production period, as a function of (β, T_b).

Meike Sec. IV: robot k runs its program (unchanged part t_o = t_c − t_h), then
the move home at override β (t_s = t_h/β, Meike (47)), then waits at home until
the period ends — t_gc + t_t inside β_valid, or t_t after a late arrival in the
forbidden zone (Meike (48)-(50), :mod:`energy_sim.cell.timing`). The brakes stay
open through the whole program — Meike's (49)-(50) count only the wait at home,
and process standstills keep them open (IV-B) — and for T_b (at least the
controller's 0.1 s) after the arrival home; then they close and the drives are
off until the period ends. The robot's ``brakes`` settings are not used here:
the strategies set T_b.

E_k(β, T_b) = ∫ P_ac over the period (Meike (2), (42) with the window of the
Table III numbers, t_gc + t_t). Two decisions make a period a function of
(β, T_b) alone, and fast:

* **Periodic steady state.** The cell repeats its cycle, so a period starts
  from the DC-bus state its own end leaves (the capacitor charge left when the
  brakes close), found as a fixed point: usually one pass, since the first move
  of the program discharges the capacitor to U_dc,d whatever it started with.
* **Fixed average currents.** The average currents of Meike (22)/(33) — the
  operating point of the converters' fans — are those of the robot's reference
  cycle (O1: β = 1, T_b = 20 s) for every (β, T_b): the fan follows the thermal
  load, whose time constant spans many cycles. (A per-period average would make
  the program part's DC bus depend on β through a constant fan load.)

Then only the move home and the wait at home depend on (β, T_b).
:meth:`CellRobot.energy` evaluates exactly those — the move home at β from the
cached reference split by the β identity (Meike (37)), the wait as a constant
holding load — from the cached bus state at the end of the unchanged part, and
corrects the unchanged part for the periodic start state only as long as the
two trajectories differ, all in one compiled call
(:func:`energy_sim.drive.kernels.period_sums`, docs/derivations.md §8).
:meth:`CellRobot.period` computes the same period as one whole trace (for
reports and trace files); both agree to ~1e-12.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from energy_sim.cell.retime import retime_plan, retime_samples, with_standstill_durations
from energy_sim.cell.timing import CellTiming, RobotTiming, brake_durations
from energy_sim.drive import kernels
from energy_sim.drive.brakes import effective_brake_delay
from energy_sim.drive.chain import AverageCurrents, PowerTrace, drive_constants, simulate_drive
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.drive.ledger import EnergyLedger, energy_ledger
from energy_sim.dynamics.inverse import SplitTorques
from energy_sim.dynamics.loads import JointLoads, at_override, joint_loads, motor_loads
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import (
    SETTLE_S,
    Motion,
    ProgramPlan,
    ProgramSpec,
    standstill_nodes,
)
from energy_sim.motion.trajectory import check_override
from energy_sim.robot.columns import axis_columns
from energy_sim.robot.model import RobotModel
from energy_sim.robot.params import RobotParams
from energy_sim.robot.run import MAX_SAMPLES, check_samples

#: DC-bus state of an idle robot: capacitor charged to U_dc,d, chopper off.
IDLE_BUS = DcBusState(S_J=0.0, m_J=0.0, gamma_D=0)
#: The reference cycle whose average currents the fans follow (strategy O1).
REFERENCE_BETA, REFERENCE_T_B_S = 1.0, 20.0
#: Fixed-point passes for the periodic bus state, and its tolerance [J].
MAX_PASSES, PERIODIC_TOL_J = 30, 1e-9


def rebase(state: DcBusState) -> DcBusState:
    """The same bus state with the running sum restarted at 0 (E = S − m kept)."""
    E = state.S_J - state.m_J
    if E == 0.0 and state.gamma_D == 0:
        return IDLE_BUS
    return DcBusState(0.0, -E, int(state.gamma_D))


class PeriodParts(NamedTuple):
    """Grid energy of one period [J] by phase; they sum to the period's E_J (in this order)."""

    program_J: float  #: the unchanged part of the program, [0, t_o)
    move_home_J: float  #: the move home at β, [t_o, t_o + t_s)
    hold_J: float  #: waiting at home with the brakes open (drives holding)
    brakes_closed_J: float  #: waiting at home with the brakes closed (cabinet only)


@dataclass(frozen=True)
class PeriodEnergy:
    """One robot over one period at (β, T_b): energies only (the fast evaluation).

    ``E_J`` is the sum of ``parts`` (in their order); ``ledger`` splits the same
    energy by destination (Meike (12)-(34)); ``E_m_J``/``E_idle_J``/``E_br_J``
    are the actuator terms of Meike Fig. 5 over the part β changes.
    """

    beta: float
    T_b_s: float
    t_prog_end_s: float  #: arrival home, t_o + t_s
    t_close_s: float  #: brakes close (>= period end: they never do)
    period_s: float
    forbidden: bool
    brake_cycles: int  #: switching cycles in the period (one closing, if any)
    parts: PeriodParts
    ledger: EnergyLedger
    start: DcBusState  #: periodic bus state at the period start (= its end)
    E_m_J: float  #: ∫ΣP_mel during the move home
    E_idle_J: float  #: ∫ΣP_mel waiting at home with the brakes open
    E_br_J: float  #: ∫P_br from the start of the move home

    @property
    def E_J(self) -> float:
        p = self.parts
        return p.program_J + p.move_home_J + p.hold_J + p.brakes_closed_J


@dataclass(frozen=True)
class PeriodRun:
    """One robot over one period at (β, T_b) as a whole trace (reports, trace files)."""

    beta: float
    T_b_s: float
    t_prog_end_s: float  #: arrival home, t_o + t_s
    t_close_s: float  #: brakes close (>= period end: they never do)
    period_s: float
    forbidden: bool
    trace: PowerTrace
    ledger: EnergyLedger
    brake_cycles: int  #: switching cycles in the period (one closing, if any)
    start: DcBusState  #: periodic bus state at the period start (= its end)

    @property
    def E_J(self) -> float:
        return self.ledger.E_ac_J


class _Parts(NamedTuple):
    """The β-dependent timing of one period and the nodes of the wait at home."""

    beta: float
    t_end_prog: float
    period_end: float
    t_close: float
    forbidden: bool
    t_home: np.ndarray  #: sample instants of the scaled move home
    t_wait: np.ndarray  #: nodes of the wait, t_end_prog .. period_end


class _Cache(NamedTuple):
    """Per cell timing: the fans' average currents and the unchanged part from an idle bus."""

    avg: AverageCurrents
    pre_sums: np.ndarray  #: kernels.SUM_FIELDS of [0, t_o) from IDLE_BUS
    pre_end: DcBusState
    fast: tuple = ()  #: the timing's arguments of kernels.period_sums (after the robot's)
    timing: tuple = ()  #: t_t, t_gc + t_t − t_o, t_o, t_h, β_min [s, s, s, s, 1] (_timing_at)


class CellRobot:
    """One robot of the cell with its reference program split by MuJoCo once."""

    def __init__(
        self,
        name: str,
        params: RobotParams,
        program: ProgramSpec,
        dt_s: float = 1e-3,
        standstill_dt_s: float | None = 0.05,
        *,
        max_samples: int | None = MAX_SAMPLES,
        _reference: tuple[RobotModel, ProgramPlan, Motion, SplitTorques] | None = None,
    ) -> None:
        self.name = name
        self.program = program
        self.dt_s = dt_s
        self.standstill_dt_s = standstill_dt_s
        self.max_samples = max_samples
        if _reference is None:
            self.robot = RobotModel(params)
            self.plan = self.robot.plan(program, home_override=1.0)
            check_samples(self.plan, dt_s, None, standstill_dt_s, max_samples)
            s = self.plan.sample(dt_s, standstill_dt_s=standstill_dt_s)
            self.robot.check_motion(self.plan, s)
            self.split = self.robot.split(self.plan, s)  # piece by piece if the load changes
        else:  # with_standstills: the compiled model and a re-timed reference
            self.robot, self.plan, s, self.split = _reference
        self.motion = s
        tm = self.plan.timings()
        try:
            self.timing = RobotTiming(tm.t_c, tm.t_h)
        except ParameterError as exc:
            raise ParameterError(f"robot {name}: {exc} (its program needs a move home)") from None
        in_home_move = np.array([seg.home_move for seg in self.plan.segments] + [False])
        home = in_home_move[s.segment]  # [t_o, t_c) at reference instants
        pre = (s.segment >= 0) & ~home  # [0, t_o)
        self._hold = _take(s, self.split, s.segment < 0)  # the arrival sample: home pose, rest
        self._pre_motion, self._pre_split = _take(s, self.split, pre)
        self._home_motion, self._home_split = _take(s, self.split, home)
        self._G = np.ascontiguousarray(self.robot.gear, dtype=float)
        t_pre = np.append(self._pre_motion.t, self._home_motion.t[0])
        self._pre_dt = np.diff(t_pre)
        self._use_params(params)

    def _use_params(self, params: RobotParams) -> None:
        """The parts that depend on friction and drive (not on the split): loads, constants."""
        self._pre_loads = joint_loads(self._pre_split, self._pre_motion.qd, params.friction)
        self._pre_motor = motor_loads(self._pre_loads, self._pre_motion.qd, self.robot.gear)
        hold_loads = joint_loads(self._hold[1], self._hold[0].qd, params.friction)
        self._hold_motor = motor_loads(hold_loads, self._hold[0].qd, self.robot.gear)
        # arrays of the compiled loops
        self._drive = drive_constants(params.drive)
        self._Kc = np.asarray(params.friction.K_c_Nm, dtype=float)
        self._Kv = np.asarray(params.friction.K_v_Nm_s_per_rad, dtype=float)
        self._cache: dict[tuple[float, float], _Cache] = {}
        self.__dict__.pop("_fast", None)  # the fused kernel's arrays hold friction and drive

    def with_params(self, params: RobotParams) -> CellRobot:
        """This robot with other parameters, without MuJoCo when the mechanics are unchanged.

        The reference plan, its samples and the MuJoCo split (τ_I, τ_g) depend
        only on the payload, the balancer and the motion limits (and the
        program); friction enters through the loads (Meike (7)) and the drive
        through the chain, so a change of ``friction``, ``drive`` or ``brakes``
        keeps the split and recomputes the loads and the cached periods. Any
        other change builds the robot anew (MuJoCo once). Returns a new robot;
        this one is unchanged.
        """
        old = self.params
        if not isinstance(params, RobotParams):
            raise ParameterError(f"params = {params!r}: expected RobotParams")
        same_mechanics = (
            params.payload == old.payload
            and params.balancer == old.balancer
            and params.limits == old.limits
        )
        if not same_mechanics:
            return CellRobot(
                self.name,
                params,
                self.program,
                self.dt_s,
                self.standstill_dt_s,
                max_samples=self.max_samples,
            )
        other = copy.copy(self)
        other.robot = self.robot.with_params(params)
        other._use_params(params)
        return other

    @property
    def params(self) -> RobotParams:
        return self.robot.params

    def with_standstills(self, durations_s) -> CellRobot:
        """This robot with its program's standstills lasting ``durations_s`` [s].

        One duration per standstill step, in program order
        (:func:`energy_sim.cell.retime.standstill_durations` gives the current
        ones). Neither Ruckig nor MuJoCo runs again: the moves' samples and
        split are reused and the standstills resampled
        (:mod:`energy_sim.cell.retime`); the result equals a robot built from
        the re-timed program to rounding. The compiled model is shared.
        """
        program = with_standstill_durations(self.program, durations_s)
        plan = retime_plan(self.plan, program)
        check_samples(plan, self.dt_s, None, self.standstill_dt_s, self.max_samples)
        motion, split = retime_samples(
            self.plan, self.motion, self.split, plan, self.dt_s, self.standstill_dt_s
        )
        ref = (self.robot, plan, motion, split)
        return CellRobot(
            self.name,
            self.params,
            program,
            self.dt_s,
            self.standstill_dt_s,
            max_samples=self.max_samples,
            _reference=ref,
        )

    # --- the period's timing ----------------------------------------------------------

    def _parts(self, beta: float, T_b_s: float, cell: CellTiming) -> _Parts:
        beta = check_override(beta, f"{self.name} beta")
        t_o = self.timing.t_o_s
        dur = brake_durations(self.timing, beta, T_b_s, t_gc_s=cell.t_gc_s, t_t_s=cell.t_t_s)
        t_end_prog = t_o + float(dur.t_s_s)
        period_end = t_end_prog + float(dur.t_wait_s)
        t_close = t_end_prog + effective_brake_delay(T_b_s)
        if period_end > t_end_prog:
            t_wait = standstill_nodes(
                t_end_prog, period_end, self.dt_s, self.standstill_dt_s, extra=(t_close,)
            )
        else:  # no wait (t_t = 0 and the program fills the cycle): the arrival ends it
            t_wait = np.array([t_end_prog])
        t0 = self._home_motion.t[0]  # the move home starts at t_o (its first node)
        t_home = t0 + (self._home_motion.t - t0) / beta  # Meike (37): q_O(β(t − t_o))
        return _Parts(beta, t_end_prog, period_end, t_close, bool(dur.forbidden), t_home, t_wait)

    # --- the whole trace (reports, traces, the reference of the fast path) -----------

    def period(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodRun:
        """The period at (β, T_b) as one whole drive trace, from its periodic bus state."""
        avg = self._cached(cell).avg
        return self._period(self._parts(beta, T_b_s, cell), T_b_s, avg)

    def _period(self, p: _Parts, T_b_s: float, avg) -> PeriodRun:
        home_motion, home_loads = self._home_at(p.beta)
        home = motor_loads(home_loads, home_motion.qd, self.robot.gear)
        n_wait = len(p.t_wait)
        hold = self._hold_motor
        t = np.concatenate([self._pre_motion.t, home_motion.t, p.t_wait])
        tau = np.concatenate(
            [self._pre_motor.tau_m, home.tau_m, np.repeat(hold.tau_m, n_wait, axis=0)]
        )
        omega = np.concatenate(
            [self._pre_motor.omega_m, home.omega_m, np.repeat(hold.omega_m, n_wait, axis=0)]
        )
        return self._drive_trace(p, T_b_s, p.t_end_prog, t, tau, omega, avg)

    def _home_at(self, beta: float) -> tuple[Motion, JointLoads]:
        """The move home at β from the reference split (Meike (37)), from its first node."""
        t0 = float(self._home_motion.t[0])
        return at_override(self._home_motion, self._home_split, self.params.friction, beta, t0)

    def _drive_trace(self, p: _Parts, T_b_s, t_end_prog, t, tau, omega, avg) -> PeriodRun:
        """The drive chain over the samples ``t`` (loads (N, 6)) from the periodic bus state."""
        gamma = (t < p.t_close - 1e-12).astype(np.int8)  # Meike (35): open until T_b after arrival
        steps = np.diff(t)
        start = IDLE_BUS
        for _ in range(MAX_PASSES):  # the periodic steady state: start = end
            trace = simulate_drive(
                self.params.drive,
                steps,
                tau[:-1],
                omega[:-1],
                gamma[:-1],
                avg=avg,
                bus_state=start,
            )
            end = rebase(trace.bus_final)
            if _same_state(end, start):
                break
            start = end
        else:
            raise ParameterError(
                f"{self.name}: the DC bus reaches no periodic state in {MAX_PASSES} periods "
                f"at beta = {p.beta!r}, T_b = {T_b_s!r} s"
            )
        return PeriodRun(
            beta=p.beta,
            T_b_s=T_b_s,
            t_prog_end_s=t_end_prog,
            t_close_s=p.t_close,
            period_s=p.period_end,
            forbidden=p.forbidden,
            trace=trace,
            ledger=energy_ledger(trace),
            brake_cycles=int(p.t_close < p.period_end - 1e-12),
            start=start,
        )

    def period_direct(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodRun:
        """The same period computed independently: Ruckig re-plans the program at β and
        MuJoCo splits the loads again (no β identity). A cross-check of :meth:`period`.
        """
        parts = self._parts(beta, T_b_s, cell)  # the timing only
        p = self.robot.plan(self.program, home_override=beta)
        s = p.sample(self.dt_s, standstill_dt_s=self.standstill_dt_s)
        prog = s.segment >= 0
        piece = p.payload_index(s.segment[prog])
        split = self.robot.split_pieces(p, piece, s.q[prog], s.qd[prog], s.qdd[prog])  # MuJoCo
        loads = motor_loads(
            joint_loads(split, s.qd[prog], self.params.friction), s.qd[prog], self.robot.gear
        )
        t_end = p.duration_s
        if parts.period_end > t_end:
            t_wait = standstill_nodes(
                t_end, parts.period_end, self.dt_s, self.standstill_dt_s, extra=(parts.t_close,)
            )
        else:
            t_wait = np.array([t_end])
        t = np.concatenate([s.t[prog], t_wait])
        n = len(t_wait)
        last = p.payload_index(s.segment[-1:])  # at home with the last load
        hold = self.robot.split_pieces(p, last, s.q[-1:], np.zeros((1, 6)), np.zeros((1, 6)))
        tau = np.concatenate([loads.tau_m, np.repeat(hold.tau_g / self.robot.gear, n, axis=0)])
        omega = np.concatenate([loads.omega_m, np.zeros((n, 6))])
        return self._drive_trace(parts, T_b_s, t_end, t, tau, omega, self._cached_avg(cell))

    def period_motion(
        self, beta: float, T_b_s: float, cell: CellTiming
    ) -> tuple[Motion, JointLoads]:
        """The motion and joint loads of the period at (β, T_b), one sample per trace row + 1."""
        p = self._parts(beta, T_b_s, cell)
        home_motion, home_loads = self._home_at(p.beta)
        n_wait = len(p.t_wait)
        wait = Motion(*(np.repeat(x, n_wait, axis=0) for x in self._hold[0]))._replace(t=p.t_wait)
        hold = joint_loads(self._hold[1], self._hold[0].qd, self.params.friction)
        wait_loads = JointLoads(*(np.repeat(x, n_wait, axis=0) for x in hold))
        motion = Motion(
            *(np.concatenate(x) for x in zip(self._pre_motion, home_motion, wait, strict=True))
        )
        loads = JointLoads(
            *(np.concatenate(x) for x in zip(self._pre_loads, home_loads, wait_loads, strict=True))
        )
        return motion, loads

    # --- the fast evaluation ------------------------------------------------------------

    def _cached_avg(self, cell: CellTiming) -> AverageCurrents:
        return self._cached(cell).avg

    def fan_currents(self, cell: CellTiming) -> AverageCurrents:
        """The average currents of Meike (22)/(33) every period uses: the O1 cycle's."""
        return self._cached(cell).avg

    def _cached(self, cell: CellTiming) -> _Cache:
        """The fans' average currents (from the O1 cycle) and the unchanged part, per timing."""
        key = (cell.t_gc_s, cell.t_t_s)
        if key not in self._cache:
            ref = self._period(self._parts(REFERENCE_BETA, REFERENCE_T_B_S, cell), 20.0, "run")
            avg = AverageCurrents(
                np.asarray(ref.trace.avg.I_ph_A, dtype=float), float(ref.trace.avg.I_dc_A)
            )
            sums = np.zeros(kernels.N_SUMS)
            end = self._split_sums(
                self._pre_split, self._pre_motion.qd, self._pre_dt, 1.0, avg, IDLE_BUS, sums
            )
            fast = (avg.I_ph_A, float(avg.I_dc_A), sums, *end)
            tm, (t_gc, t_t) = self.timing, key
            beta_min = tm.t_h_s / (t_gc - tm.t_c_s + tm.t_h_s)  # Meike (44), (45)
            timing = (t_t, t_gc + t_t - tm.t_o_s, tm.t_o_s, tm.t_h_s, beta_min)
            self._cache[key] = _Cache(avg, sums, end, fast, timing)
        return self._cache[key]

    def _split_sums(self, split, qd, dt, beta, avg, state, out) -> DcBusState:
        d = self._drive
        S, m, g = kernels.sums_split(
            split.tau_I,
            split.tau_g,
            qd,
            dt,
            beta,
            self._Kc,
            self._Kv,
            self._G,
            d.K,
            avg.I_ph_A,
            d.Q,
            avg.I_dc_A,
            d.P_br,
            d.P_cab,
            d.B,
            *state,
            out,
        )
        return DcBusState(float(S), float(m), int(g))

    def _hold_sums(self, p: _Parts, avg, state, out_on, out_off) -> DcBusState:
        d = self._drive
        S, m, g = kernels.sums_hold(
            self._hold_motor.tau_m[0],
            p.t_wait,
            p.t_close,
            d.K,
            avg.I_ph_A,
            d.Q,
            avg.I_dc_A,
            d.P_br,
            d.P_cab,
            d.B,
            *state,
            out_on,
            out_off,
        )
        return DcBusState(float(S), float(m), int(g))

    @cached_property
    def _fast(self) -> tuple:
        """The robot's arguments of :func:`kernels.period_sums` (β-independent, built once).

        The move home's reference split and speeds transposed to one row per axis
        (the kernel's vectorised axis pass reads them contiguously), its instants;
        the unchanged part's split, speeds and steps (for the periodic correction);
        the holding torque at home; the wait's sampling; friction, gears, drive.
        """
        d = self._drive
        coarse = -1.0 if self.standstill_dt_s is None else float(self.standstill_dt_s)
        home = (self._home_split.tau_I, self._home_split.tau_g, self._home_motion.qd)
        return (
            *(np.ascontiguousarray(x.T, dtype=float) for x in home),
            np.ascontiguousarray(self._home_motion.t, dtype=float),
            self._pre_split.tau_I,
            self._pre_split.tau_g,
            self._pre_motion.qd,
            self._pre_dt,
            np.ascontiguousarray(self._hold_motor.tau_m[0], dtype=float),
            float(self.dt_s),
            coarse,
            float(SETTLE_S),
            self._Kc,
            self._Kv,
            self._G,
            d.K,
            d.Q,
            float(d.P_br),
            float(d.P_cab),
            d.B,
        )

    @staticmethod
    def _timing_at(beta: float, T_b_s: float, timing: tuple):
        """(t_o + t_s, period end, t_close, forbidden) of :meth:`_parts`, as scalars [s].

        The arithmetic of :func:`energy_sim.cell.timing.brake_durations` (Meike
        (45), (47)-(50)), operation for operation, on floats instead of arrays
        (tested equal); ``timing`` is the cached ``_Cache.timing`` of the cell
        timing, whose checks ran when it was cached.
        """
        t_t, t_rest, t_o, t_h, beta_min = timing
        t_s = t_h / beta  # (47)
        t_wait = max(t_rest - t_s, t_t)  # t_r of (49) inside β_valid, t_t (50) outside
        t_end = t_o + t_s
        return t_end, t_end + t_wait, t_end + effective_brake_delay(T_b_s), beta < beta_min

    def _period_sums(self, beta: float, T_b_s: float, cell: CellTiming):
        """The fused fast period: (β, timing, sums (5, N_SUMS) by phase, start, end)."""
        c = self._cached(cell)
        beta = check_override(beta, f"{self.name} beta")
        t_end, period_end, t_close, forbidden = self._timing_at(beta, T_b_s, c.timing)
        out = np.empty((5, kernels.N_SUMS))
        status, sS, sm, sg, eS, em, eg = kernels.period_sums(
            beta,
            t_end,
            period_end,
            t_close,
            *self._fast,
            *c.fast,
            MAX_PASSES,
            PERIODIC_TOL_J,
            out,
        )
        if status != kernels.PERIODIC:
            raise ParameterError(
                f"{self.name}: the DC bus reaches no periodic state in {MAX_PASSES} periods "
                f"at beta = {beta!r}, T_b = {T_b_s!r} s"
            )
        timing = (t_end, period_end, t_close, forbidden)
        return beta, timing, out, DcBusState(sS, sm, sg), DcBusState(eS, em, eg)

    def energy(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodEnergy:
        """The period at (β, T_b) from the cached unchanged part (equals :meth:`period`).

        One compiled call (:func:`energy_sim.drive.kernels.period_sums`): the move
        home at β, the wait at home and the periodic bus state; the numbers of the
        stage-by-stage evaluation (:meth:`_energy_stages`) bit for bit.
        """
        beta, (t_end, period_end, t_close, forbidden), out, start, end = self._period_sums(
            beta, T_b_s, cell
        )
        pre, home, hold, off, total = out.tolist()
        W_d = float(self._drive.B[kernels.B_WD])
        ledger = EnergyLedger(
            E_ac_J=total[kernels.S_AC],
            E_mech_net_J=total[kernels.S_MECH],
            E_Cu_J=total[kernels.S_CU],
            E_Fe_J=total[kernels.S_FE],
            E_add_J=total[kernels.S_ADD],
            E_inv_loss_J=total[kernels.S_INV],
            E_rec_loss_J=total[kernels.S_REC],
            E_D_J=total[kernels.S_D],
            E_br_J=total[kernels.S_BR],
            E_cab_J=total[kernels.S_CAB],
            dW_C_J=(W_d + (end.S_J - end.m_J)) - (W_d + (start.S_J - start.m_J)),
        )
        return PeriodEnergy(
            beta=beta,
            T_b_s=T_b_s,
            t_prog_end_s=t_end,
            t_close_s=t_close,
            period_s=period_end,
            forbidden=forbidden,
            brake_cycles=int(t_close < period_end - 1e-12),
            parts=PeriodParts(
                pre[kernels.S_AC], home[kernels.S_AC], hold[kernels.S_AC], off[kernels.S_AC]
            ),
            ledger=ledger,
            start=start,
            E_m_J=home[kernels.S_MEL],
            E_idle_J=hold[kernels.S_MEL],
            E_br_J=home[kernels.S_BR] + hold[kernels.S_BR],
        )

    def energies(self, betas, T_b_s: float, cell: CellTiming) -> np.ndarray:
        """E_J [J] of :meth:`energy` for an array of β at one T_b (shape of ``betas``)."""
        b = np.asarray(betas, dtype=float)
        E = np.empty(b.size)
        for i, x in enumerate(b.ravel().tolist()):
            a = self._period_sums(x, T_b_s, cell)[2][:4, kernels.S_AC].tolist()
            E[i] = a[0] + a[1] + a[2] + a[3]  # PeriodEnergy.E_J: the parts in their order
        return E.reshape(b.shape)

    # --- the stage-by-stage evaluation (the reference of the fused one) -------------

    def _energy_stages(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodEnergy:
        """:meth:`energy` stage by stage: one compiled call per stage and pass, with the
        timing of :meth:`_parts` (the reference the fused kernel is tested against)."""
        c = self._cached(cell)
        p = self._parts(beta, T_b_s, cell)
        home_dt = np.diff(np.append(p.t_home, p.t_end_prog))
        pre_sums, pre_end, start = c.pre_sums, c.pre_end, IDLE_BUS
        for _ in range(MAX_PASSES):
            home = np.zeros(kernels.N_SUMS)
            arrival = self._split_sums(
                self._home_split, self._home_motion.qd, home_dt, p.beta, c.avg, pre_end, home
            )
            hold, off = np.zeros(kernels.N_SUMS), np.zeros(kernels.N_SUMS)
            end = rebase(self._hold_sums(p, c.avg, arrival, hold, off))
            if _same_state(end, start):
                break
            start = end
            # the unchanged part from the periodic start: run it beside the cached
            # (idle-start) trajectory until the two meet, and correct by the difference
            a, b = np.zeros(kernels.N_SUMS), np.zeros(kernels.N_SUMS)
            d = self._drive
            j, S, m, g = kernels.sums_merge(
                self._pre_split.tau_I,
                self._pre_split.tau_g,
                self._pre_motion.qd,
                self._pre_dt,
                1.0,
                self._Kc,
                self._Kv,
                self._G,
                d.K,
                c.avg.I_ph_A,
                d.Q,
                c.avg.I_dc_A,
                d.P_br,
                d.P_cab,
                d.B,
                *start,
                *IDLE_BUS,
                a,
                b,
            )
            if j < len(self._pre_dt):  # merged at sample j: the rest is the cached run
                pre_sums, pre_end = c.pre_sums + (a - b), c.pre_end
                break
            pre_sums, pre_end = a, DcBusState(float(S), float(m), int(g))  # iterate it all
        else:
            raise ParameterError(
                f"{self.name}: the DC bus reaches no periodic state in {MAX_PASSES} periods "
                f"at beta = {p.beta!r}, T_b = {T_b_s!r} s"
            )
        total = pre_sums + home + hold + off
        W_d = float(self._drive.B[kernels.B_WD])
        ledger = EnergyLedger(
            E_ac_J=float(total[kernels.S_AC]),
            E_mech_net_J=float(total[kernels.S_MECH]),
            E_Cu_J=float(total[kernels.S_CU]),
            E_Fe_J=float(total[kernels.S_FE]),
            E_add_J=float(total[kernels.S_ADD]),
            E_inv_loss_J=float(total[kernels.S_INV]),
            E_rec_loss_J=float(total[kernels.S_REC]),
            E_D_J=float(total[kernels.S_D]),
            E_br_J=float(total[kernels.S_BR]),
            E_cab_J=float(total[kernels.S_CAB]),
            dW_C_J=(W_d + (end.S_J - end.m_J)) - (W_d + (start.S_J - start.m_J)),
        )
        return PeriodEnergy(
            beta=p.beta,
            T_b_s=T_b_s,
            t_prog_end_s=p.t_end_prog,
            t_close_s=p.t_close,
            period_s=p.period_end,
            forbidden=p.forbidden,
            brake_cycles=int(p.t_close < p.period_end - 1e-12),
            parts=PeriodParts(
                float(pre_sums[kernels.S_AC]),
                float(home[kernels.S_AC]),
                float(hold[kernels.S_AC]),
                float(off[kernels.S_AC]),
            ),
            ledger=ledger,
            start=start,
            E_m_J=float(home[kernels.S_MEL]),
            E_idle_J=float(hold[kernels.S_MEL]),
            E_br_J=float(home[kernels.S_BR] + hold[kernels.S_BR]),
        )


def _same_state(a: DcBusState, b: DcBusState, exact: bool = False) -> bool:
    """Equal bus states: bit for bit (``exact``) or the same charge to 1e-9 J and chopper."""
    if exact:
        return a.S_J == b.S_J and a.m_J == b.m_J and a.gamma_D == b.gamma_D
    Ea, Eb = a.S_J - a.m_J, b.S_J - b.m_J
    return a.gamma_D == b.gamma_D and math.isclose(Ea, Eb, rel_tol=0.0, abs_tol=PERIODIC_TOL_J)


def _take(motion: Motion, split: SplitTorques, rows: np.ndarray) -> tuple[Motion, SplitTorques]:
    return (
        Motion(*(np.ascontiguousarray(x[rows]) for x in motion)),
        SplitTorques(*(np.ascontiguousarray(x[rows]) for x in split)),
    )


class Cell:
    """The robots of the cell and their common timing (t_gc, t_t)."""

    def __init__(self, robots: list[CellRobot], t_t_s: float) -> None:
        self.robots = robots
        self.timing = CellTiming(tuple(r.timing for r in robots), t_t_s)

    def axis_columns(self, k: int, run: PeriodRun) -> dict[str, np.ndarray]:
        """Per-axis trace columns of robot k's ``run`` (see :mod:`energy_sim.robot.columns`)."""
        motion, loads = self.robots[k].period_motion(run.beta, run.T_b_s, self.timing)
        return axis_columns(motion, loads, run.trace)

    def energy(self, k: int, beta: float, T_b_s: float) -> float:
        """E_k(β, T_b) [J] over the period (Meike (2), (42)), from the fast evaluation."""
        return self.robots[k].energy(beta, T_b_s, self.timing).E_J

    def period(self, k: int, beta: float, T_b_s: float) -> PeriodEnergy:
        """Robot k's period at (β, T_b): energies by phase and by destination."""
        return self.robots[k].energy(beta, T_b_s, self.timing)
