"""A drive bank that keeps every step: the power traces of a coupled forward run.

:class:`RecordingBank` is a :class:`~energy_sim.drive.chain.DriveBank` whose
compiled step writes straight into preallocated rows (no copy per step), so
the step hook of a forward simulation (:meth:`RecordingBank.on_step`) yields a
full :class:`~energy_sim.drive.chain.PowerTrace` per robot at the end
(:meth:`RecordingBank.traces`) — the same numbers as :func:`simulate_drive` on
the recorded loads with the same ``avg`` and start state (tested to 1e-9).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from energy_sim.drive import kernels
from energy_sim.drive.chain import AverageCurrents, BankSample, DriveBank, PowerTrace
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.drive.params import DriveParams
from energy_sim.exceptions import DriveError

_S_ROW = {name: i for i, name in enumerate(BankSample._fields[:16])}
_A_ROW = {name: i for i, name in enumerate(BankSample._fields[16:])}


class RecordingBank(DriveBank):
    """R robots' drive chains stepped together, every step kept (up to ``n_steps``).

    Arguments as :class:`DriveBank`, plus ``n_steps``: the steps to record. The
    bank's uniform step Δt is the physics step of the run it is coupled to.
    """

    def __init__(
        self,
        params: Sequence[DriveParams],
        dt_s: float,
        n_steps: int,
        *,
        avg: Sequence[AverageCurrents] | Literal["running"] = "running",
        bus_states: Sequence[DcBusState] | None = None,
    ) -> None:
        super().__init__(params, dt_s, avg=avg, bus_states=bus_states)
        if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 1:
            raise DriveError(f"n_steps = {n_steps!r}: must be an integer >= 1")
        R, n = self.n_robots, self.n_axes
        self._A = np.empty((int(n_steps), 10, R, n))
        self._S_rec = np.empty((int(n_steps), 16, R))

    @property
    def capacity(self) -> int:
        """Steps the bank can record."""
        return len(self._A)

    def on_step(
        self, t_s: float, tau_m_Nm: ArrayLike, omega_m_rad_s: ArrayLike, gamma_br: ArrayLike
    ) -> np.ndarray:
        """One recorded step of Δt from ``t_s`` [s]; returns P_ac (R,) [W] (a view of the row)."""
        k = self.steps
        if k >= len(self._A):
            raise DriveError(f"on_step: the bank records {len(self._A)} steps, this is step {k}")
        self._advance(*self._inputs(tau_m_Nm, omega_m_rad_s, gamma_br), self._A[k], self._S_rec[k])
        return self._S_rec[k, 0]

    def traces(self, t0_s: float = 0.0) -> tuple[PowerTrace, ...]:
        """One :class:`PowerTrace` per robot of the steps recorded so far (from ``t0_s``)."""
        N = self.steps
        if N == 0:
            raise DriveError("traces: no step recorded yet")
        A, S = self._A[:N], self._S_rec[:N]
        t = t0_s + self.dt * np.arange(N)
        out = []
        for r, state in enumerate(self.bus_states):
            s = {name: np.ascontiguousarray(S[:, i, r]) for name, i in _S_ROW.items()}
            a = {name: np.ascontiguousarray(A[:, i, r]) for name, i in _A_ROW.items()}
            if self._running:
                avg = AverageCurrents(a["I_ph_avg"], s["I_dc_avg"])
            else:
                avg = AverageCurrents(self._I_fixed[r].copy(), float(self._Idc_fixed[r]))
            out.append(
                PowerTrace(
                    t=t,
                    dt=self.dt,
                    **{f: s[f] for f in kernels.TRACE_FIELDS[:13]},  # P_ac .. I_dc
                    gamma_br=s["gamma_br"].astype(np.int8),
                    gamma_D=s["gamma_D"].astype(np.int8),
                    P_m=a["P_m"],
                    P_mel=a["P_mel"],
                    P_Cu=a["P_Cu"],
                    P_Fe=a["P_Fe"],
                    P_add=a["P_add"],
                    P_inv_loss=a["P_inv_loss"],
                    I_ph=a["I_ph"],
                    tau_m=a["tau_m"],
                    omega_m=a["omega_m"],
                    W_C0=float(self.W_C0[r]),
                    avg=avg,
                    bus_final=state,
                )
            )
        return tuple(out)
