"""Energy of each robot of the cell over one production period, as a function of (β, T_b).

Meike Sec. IV: robot k runs its program (unchanged part t_o = t_c − t_h),
then the move home at override β (t_s = t_h/β, Meike (47)), then waits at
home until the period ends — t_gc + t_t inside β_valid, or t_t after a late
arrival in the forbidden zone (Meike (48)-(50), :mod:`energy_sim.cell_timing`).
The brakes stay open through the whole program — Meike's (49)-(50) count
only the wait at home, and process standstills keep them open (IV-B); a
``wait`` standstill inside a cell program does not close them either — and
for T_b (at least the controller's 0.1 s) after the arrival home; then they
close and the drives are off until the period ends. The robot section's
``brakes`` is not used here: the strategies set T_b.

E_k(β, T_b) = ∫ P_ac over the period (Meike (2), (42) with the window of the
Table III numbers, t_gc + t_t). The MuJoCo split of the reference (β = 1)
program is computed once per robot; every (β, T_b) is then array arithmetic
(Meike (37)) plus one drive-chain call — no MuJoCo call per β.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from energy_sim.cell_timing import CellTiming, RobotTiming, brake_durations, effective_brake_delay
from energy_sim.drive import EnergyLedger, PowerTrace, energy_ledger, simulate_drive
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.dynamics import motor_loads
from energy_sim.exceptions import ParameterError
from energy_sim.program import ProgramSpec, standstill_nodes
from energy_sim.robot_program import RobotModel, RobotSpec
from energy_sim.trajectory import check_override

#: DC-bus state of an idle robot: capacitor charged to U_dc,d, chopper off.
IDLE_BUS = DcBusState(S_J=0.0, m_J=0.0, gamma_D=0)


@dataclass(frozen=True)
class PeriodRun:
    """One robot over one period at (β, T_b): the drive trace and its ledger."""

    beta: float
    T_b_s: float
    t_prog_end_s: float  # arrival home, t_o + t_s
    t_close_s: float  # brakes close (>= period end: they never do)
    period_s: float
    forbidden: bool
    trace: PowerTrace
    ledger: EnergyLedger
    brake_cycles: int  # switching cycles in the period (one closing, if any)

    @property
    def E_J(self) -> float:
        return self.ledger.E_ac_J


class CellRobot:
    """One robot of the cell with its reference program split by MuJoCo once."""

    def __init__(
        self,
        name: str,
        spec: RobotSpec,
        program: ProgramSpec,
        dt_s: float = 1e-3,
        standstill_dt_s: float | None = 0.05,
    ) -> None:
        self.name = name
        self.robot = RobotModel(spec)
        self.program = program
        self.dt_s = dt_s
        self.standstill_dt_s = standstill_dt_s
        self.plan = self.robot.plan(program, home_override=1.0)
        s = self.plan.sample(dt_s, standstill_dt_s=standstill_dt_s)
        self.samples = s
        self.split = self.robot.dynamics.split(s.q, s.qd, s.qdd)
        tm = self.plan.timings()
        try:
            self.timing = RobotTiming(tm.t_c, tm.t_h)
        except ParameterError as exc:
            raise ParameterError(f"robot {name}: {exc} (its program needs a move home)") from None
        in_home_move = np.array([seg.home_move for seg in self.plan.segments] + [False])
        self._home = in_home_move[s.segment]  # [t_o, t_c) at reference instants
        self._pre = (s.segment >= 0) & ~self._home  # [0, t_o)
        pre_split = self.split._replace(tau_I=self.split.tau_I[self._pre],
                                        tau_g=self.split.tau_g[self._pre])  # fmt: skip
        self._pre_loads = motor_loads(pre_split, s.qd[self._pre], self.robot.gear, spec.friction)
        self._home_split = self.split._replace(tau_I=self.split.tau_I[self._home],
                                               tau_g=self.split.tau_g[self._home])  # fmt: skip
        # holding at home: the arrival sample (q = home, q̇ = q̈ = 0)
        self._hold_tau_m = self.split.tau_g[-1] / self.robot.gear

    def period(self, beta: float, T_b_s: float, cell: CellTiming) -> PeriodRun:
        """Drive chain over one period at override β and brake delay T_b in ``cell``'s timing."""
        beta = check_override(beta, f"{self.name} beta")
        s, t_o = self.samples, self.timing.t_o_s
        dur = brake_durations(self.timing, beta, T_b_s, t_gc_s=cell.t_gc_s, t_t_s=cell.t_t_s)
        t_end_prog = t_o + float(dur.t_s_s)
        period_end = t_end_prog + float(dur.t_wait_s)
        t_close = t_end_prog + effective_brake_delay(T_b_s)
        home = motor_loads(self._home_split, s.qd[self._home], self.robot.gear,
                           self.robot.spec.friction, beta)  # Meike (37)  # fmt: skip
        t_home = t_o + (s.t[self._home] - t_o) / beta  # q_O(βt) at the reference nodes
        if period_end > t_end_prog:
            t_wait = standstill_nodes(t_end_prog, period_end, self.dt_s, self.standstill_dt_s,
                                      extra=(t_close,))  # fmt: skip
        else:  # no wait (t_t = 0 and the program fills the cycle): the arrival ends it
            t_wait = np.array([t_end_prog])
        t = np.concatenate([s.t[self._pre], t_home, t_wait])
        n_wait = len(t_wait)
        tau = np.concatenate([self._pre_loads.tau_m, home.tau_m,
                              np.broadcast_to(self._hold_tau_m, (n_wait, 6))])  # fmt: skip
        omega = np.concatenate([self._pre_loads.omega_m, home.omega_m, np.zeros((n_wait, 6))])
        gamma = (t < t_close - 1e-12).astype(np.int8)  # Meike (35): open until T_b after arrival
        steps = np.diff(t)
        # each period starts from the steady state of an idle bus (capacitor at
        # U_dc,d), not Meike (28)'s U_dc,0: no free capacitor energy per period
        trace = simulate_drive(self.robot.spec.drive, steps, tau[:-1], omega[:-1], gamma[:-1],
                               bus_state=IDLE_BUS)  # fmt: skip
        return PeriodRun(
            beta=beta, T_b_s=T_b_s, t_prog_end_s=t_end_prog, t_close_s=t_close,
            period_s=period_end, forbidden=bool(dur.forbidden), trace=trace,
            ledger=energy_ledger(trace), brake_cycles=int(t_close < period_end - 1e-12),
        )  # fmt: skip

    def axis_columns(self, run: PeriodRun) -> dict[str, np.ndarray]:
        """Per-axis columns of ``run``'s trace rows (q, q̇, q̈, τ parts, motor loads)."""
        s, beta = self.samples, run.beta
        fr, G = self.robot.spec.friction, self.robot.gear
        n_wait = len(run.trace.t) - int(self._pre.sum()) - int(self._home.sum())
        hold = lambda x: np.broadcast_to(x, (n_wait, 6))  # noqa: E731
        zero = np.zeros((n_wait, 6))
        qd_home = beta * s.qd[self._home]
        cols = {
            "q_rad": (s.q[self._pre], s.q[self._home], hold(s.q[-1])),
            "qd_rad_s": (s.qd[self._pre], qd_home, zero),
            "qdd_rad_s2": (s.qdd[self._pre], beta**2 * s.qdd[self._home], zero),
            "tau_I_Nm": (self.split.tau_I[self._pre], beta**2 * self.split.tau_I[self._home], zero),
            "tau_g_Nm": (
                self.split.tau_g[self._pre],
                self.split.tau_g[self._home],
                hold(self.split.tau_g[-1]),
            ),
            "f_Nm": (fr.torque(s.qd[self._pre]), fr.torque(qd_home), zero),
        }
        out = {key: np.concatenate(parts) for key, parts in cols.items()}
        # with the brakes closed they carry the load and the motors are off (34)
        on = run.trace.gamma_br[:, None].astype(float)
        tau_m = on * (out["tau_I_Nm"] + out["tau_g_Nm"] + out["f_Nm"]) / G
        out["tau_m_Nm"], out["omega_m_rad_s"] = tau_m, G * out["qd_rad_s"]
        return out


class Cell:
    """The robots of the cell and their common timing (t_gc, t_t)."""

    def __init__(self, robots: list[CellRobot], t_t_s: float) -> None:
        self.robots = robots
        self.timing = CellTiming(tuple(r.timing for r in robots), t_t_s)

    def energy(self, k: int, beta: float, T_b_s: float) -> float:
        """E_k(β, T_b) [J] over the period (Meike (2), (42))."""
        return self.robots[k].period(beta, T_b_s, self.timing).E_J
