"""Energy of each robot of the cell over one production period, as a function of (β, T_b).

Meike Sec. IV: robot k runs its program (unchanged part t_o = t_c − t_h),
then the move home at override β (t_s = t_h/β, Meike (47)), then waits at
home until the period ends — t_gc + t_t inside β_valid, or t_t after a late
arrival in the forbidden zone (Meike (48)-(50), :mod:`energy_sim.cell.timing`).
The brakes stay open through the whole program — Meike's (49)-(50) count
only the wait at home, and process standstills keep them open (IV-B); a
``wait`` standstill inside a cell program does not close them either — and
for T_b (at least the controller's 0.1 s) after the arrival home; then they
close and the drives are off until the period ends. The robot's ``brakes``
settings are not used here: the strategies set T_b.

E_k(β, T_b) = ∫ P_ac over the period (Meike (2), (42) with the window of the
Table III numbers, t_gc + t_t). The MuJoCo split of the reference (β = 1)
program is computed once per robot; every (β, T_b) is then array arithmetic
(Meike (37), :func:`energy_sim.dynamics.loads.at_override`) plus one
drive-chain call — no MuJoCo call per β.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from energy_sim.cell.timing import CellTiming, RobotTiming, brake_durations
from energy_sim.drive.brakes import effective_brake_delay
from energy_sim.drive.chain import PowerTrace, simulate_drive
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.drive.ledger import EnergyLedger, energy_ledger
from energy_sim.dynamics.inverse import SplitTorques
from energy_sim.dynamics.loads import JointLoads, at_override, joint_loads, motor_loads
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import Motion, ProgramSpec, standstill_nodes
from energy_sim.motion.trajectory import check_override
from energy_sim.robot.columns import axis_columns
from energy_sim.robot.model import RobotModel
from energy_sim.robot.params import RobotParams

#: DC-bus state of an idle robot: capacitor charged to U_dc,d, chopper off.
IDLE_BUS = DcBusState(S_J=0.0, m_J=0.0, gamma_D=0)


@dataclass(frozen=True)
class PeriodRun:
    """One robot over one period at (β, T_b): the drive trace and its ledger."""

    beta: float
    T_b_s: float
    t_prog_end_s: float  #: arrival home, t_o + t_s
    t_close_s: float  #: brakes close (>= period end: they never do)
    period_s: float
    forbidden: bool
    trace: PowerTrace
    ledger: EnergyLedger
    brake_cycles: int  #: switching cycles in the period (one closing, if any)

    @property
    def E_J(self) -> float:
        return self.ledger.E_ac_J


class _Parts(NamedTuple):
    """The β-dependent pieces of one period: timing, the scaled move home, the wait nodes."""

    t_end_prog: float
    period_end: float
    t_close: float
    forbidden: bool
    home_motion: Motion
    home_loads: JointLoads
    t_wait: np.ndarray


class CellRobot:
    """One robot of the cell with its reference program split by MuJoCo once."""

    def __init__(
        self,
        name: str,
        params: RobotParams,
        program: ProgramSpec,
        dt_s: float = 1e-3,
        standstill_dt_s: float | None = 0.05,
    ) -> None:
        self.name = name
        self.robot = RobotModel(params)
        self.program = program
        self.dt_s = dt_s
        self.standstill_dt_s = standstill_dt_s
        self.plan = self.robot.plan(program, home_override=1.0)
        s = self.plan.sample(dt_s, standstill_dt_s=standstill_dt_s)
        self.motion = s
        self.split = self.robot.dynamics.split(s.q, s.qd, s.qdd)
        tm = self.plan.timings()
        try:
            self.timing = RobotTiming(tm.t_c, tm.t_h)
        except ParameterError as exc:
            raise ParameterError(f"robot {name}: {exc} (its program needs a move home)") from None
        in_home_move = np.array([seg.home_move for seg in self.plan.segments] + [False])
        self._home = in_home_move[s.segment]  # [t_o, t_c) at reference instants
        self._pre = (s.segment >= 0) & ~self._home  # [0, t_o)
        self._hold = _take(s, self.split, s.segment < 0)  # the arrival sample: home pose, rest
        pre_motion, pre_split = _take(s, self.split, self._pre)
        self._pre_motion = pre_motion
        self._pre_loads = joint_loads(pre_split, pre_motion.qd, params.friction)
        self._pre_motor = motor_loads(self._pre_loads, pre_motion.qd, self.robot.gear)
        self._home_motion, self._home_split = _take(s, self.split, self._home)
        hold_loads = joint_loads(self._hold[1], self._hold[0].qd, params.friction)
        self._hold_motor = motor_loads(hold_loads, self._hold[0].qd, self.robot.gear)

    @property
    def params(self) -> RobotParams:
        return self.robot.params

    def _parts(self, beta: float, T_b_s: float, cell: CellTiming) -> _Parts:
        beta = check_override(beta, f"{self.name} beta")
        t_o = self.timing.t_o_s
        dur = brake_durations(self.timing, beta, T_b_s, t_gc_s=cell.t_gc_s, t_t_s=cell.t_t_s)
        t_end_prog = t_o + float(dur.t_s_s)
        period_end = t_end_prog + float(dur.t_wait_s)
        t_close = t_end_prog + effective_brake_delay(T_b_s)
        home_motion, home_loads = at_override(
            self._home_motion, self._home_split, self.params.friction, beta, t_o
        )  # Meike (37)
        if period_end > t_end_prog:
            t_wait = standstill_nodes(
                t_end_prog, period_end, self.dt_s, self.standstill_dt_s, extra=(t_close,)
            )
        else:  # no wait (t_t = 0 and the program fills the cycle): the arrival ends it
            t_wait = np.array([t_end_prog])
        return _Parts(
            t_end_prog, period_end, t_close, bool(dur.forbidden), home_motion, home_loads, t_wait
        )

    def period(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodRun:
        """Drive chain over one period at override β and brake delay T_b in ``cell``'s timing."""
        p = self._parts(beta, T_b_s, cell)
        home = motor_loads(p.home_loads, p.home_motion.qd, self.robot.gear)
        n_wait = len(p.t_wait)
        hold = self._hold_motor
        t = np.concatenate([self._pre_motion.t, p.home_motion.t, p.t_wait])
        tau = np.concatenate(
            [self._pre_motor.tau_m, home.tau_m, np.repeat(hold.tau_m, n_wait, axis=0)]
        )
        omega = np.concatenate(
            [self._pre_motor.omega_m, home.omega_m, np.repeat(hold.omega_m, n_wait, axis=0)]
        )
        return self._drive(p, beta, T_b_s, p.t_end_prog, t, tau, omega)

    def _drive(self, p: _Parts, beta, T_b_s, t_end_prog, t, tau, omega) -> PeriodRun:
        """The drive chain over the samples ``t`` with motor loads ``tau``, ``omega`` (N, 6)."""
        gamma = (t < p.t_close - 1e-12).astype(np.int8)  # Meike (35): open until T_b after arrival
        # each period starts from the steady state of an idle bus (capacitor at
        # U_dc,d), not Meike (28)'s U_dc,0: no free capacitor energy per period
        trace = simulate_drive(
            self.params.drive, np.diff(t), tau[:-1], omega[:-1], gamma[:-1], bus_state=IDLE_BUS
        )
        return PeriodRun(
            beta=float(beta),
            T_b_s=T_b_s,
            t_prog_end_s=t_end_prog,
            t_close_s=p.t_close,
            period_s=p.period_end,
            forbidden=p.forbidden,
            trace=trace,
            ledger=energy_ledger(trace),
            brake_cycles=int(p.t_close < p.period_end - 1e-12),
        )

    def period_direct(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodRun:
        """The same period computed independently: Ruckig re-plans the program at β and
        MuJoCo splits the loads again (no β identity). A cross-check of :meth:`period`.
        """
        parts = self._parts(beta, T_b_s, cell)  # the timing only
        p = self.robot.plan(self.program, home_override=beta)
        s = p.sample(self.dt_s, standstill_dt_s=self.standstill_dt_s)
        prog = s.segment >= 0
        split = self.robot.dynamics.split(s.q[prog], s.qd[prog], s.qdd[prog])  # MuJoCo again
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
        hold = self.robot.dynamics.split(s.q[-1:], np.zeros((1, 6)), np.zeros((1, 6)))
        tau = np.concatenate([loads.tau_m, np.repeat(hold.tau_g / self.robot.gear, n, axis=0)])
        omega = np.concatenate([loads.omega_m, np.zeros((n, 6))])
        return self._drive(parts, beta, T_b_s, t_end, t, tau, omega)

    def period_motion(
        self, beta: float, T_b_s: float, cell: CellTiming
    ) -> tuple[Motion, JointLoads]:
        """The motion and joint loads of the period at (β, T_b), one sample per trace row + 1."""
        p = self._parts(beta, T_b_s, cell)
        n_wait = len(p.t_wait)
        wait = Motion(*(np.repeat(x, n_wait, axis=0) for x in self._hold[0]))._replace(t=p.t_wait)
        hold = joint_loads(self._hold[1], self._hold[0].qd, self.params.friction)
        wait_loads = JointLoads(*(np.repeat(x, n_wait, axis=0) for x in hold))
        motion = Motion(
            *(np.concatenate(x) for x in zip(self._pre_motion, p.home_motion, wait, strict=True))
        )
        loads = JointLoads(
            *(
                np.concatenate(x)
                for x in zip(self._pre_loads, p.home_loads, wait_loads, strict=True)
            )
        )
        return motion, loads


def _take(motion: Motion, split: SplitTorques, rows: np.ndarray) -> tuple[Motion, SplitTorques]:
    return Motion(*(x[rows] for x in motion)), SplitTorques(*(x[rows] for x in split))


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
        """E_k(β, T_b) [J] over the period (Meike (2), (42))."""
        return self.robots[k].period(beta, T_b_s, self.timing).E_J
