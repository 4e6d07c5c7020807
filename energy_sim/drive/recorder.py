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
from energy_sim.drive.chain import (
    AverageCurrents,
    DriveBank,
    PowerTrace,
    power_trace,
    trace_rows,
)
from energy_sim.drive.dc_bus import DcBusState
from energy_sim.drive.params import DriveParams
from energy_sim.exceptions import DriveError
from energy_sim.jit import compiled_for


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
        N = int(n_steps)
        # step k writes column k: robot (15, N, R), axis (9, N, R, n), I_avg (N, R, n),
        # gamma_br (N, R)
        record = trace_rows(N * R, n)
        self._robot = record.robot.reshape(len(kernels.TRACE_FIELDS), N, R)
        self._axis = record.axis.reshape(len(kernels.AXIS_FIELDS), N, R, n)
        self._I_avg = record.I_avg.reshape(N, R, n)
        self._gamma = record.gamma_br.reshape(N, R)
        self._step = self._compiled_step(self._column(0))  # every column has one type
        self._many = None  # on_steps' compiled call, resolved at its first use
        self._record = (self._robot, self._axis, self._I_avg, self._gamma)

    @property
    def capacity(self) -> int:
        """Steps the bank can record."""
        return self._robot.shape[1]

    def on_step(
        self, t_s: float, tau_m_Nm: ArrayLike, omega_m_rad_s: ArrayLike, gamma_br: ArrayLike
    ) -> np.ndarray:
        """One recorded step of Δt from ``t_s`` [s]; returns P_ac (R,) [W] (a view of the row)."""
        k = self.steps
        if k >= self.capacity:
            raise DriveError(f"on_step: the bank records {self.capacity} steps, this is step {k}")
        self._advance(*self._inputs(tau_m_Nm, omega_m_rad_s, gamma_br), self._column(k))
        return self._robot[0, k]

    def on_steps(
        self, t0_s: float, tau_m_Nm: ArrayLike, omega_m_rad_s: ArrayLike, gamma_br: ArrayLike
    ) -> np.ndarray:
        """K recorded steps of Δt from ``t0_s`` [s] in one compiled call, the same numbers as
        K :meth:`on_step` calls: torques and speeds (K, R, n), brake states (K, R) 0/1;
        returns P_ac (K, R) [W] (a view of the record)."""
        R, n = self.n_robots, self.n_axes
        tau = np.ascontiguousarray(tau_m_Nm, dtype=float)
        omega = np.ascontiguousarray(omega_m_rad_s, dtype=float)
        on = np.asarray(gamma_br)
        K = tau.shape[0] if tau.ndim == 3 else -1
        if tau.shape != (K, R, n) or omega.shape != (K, R, n) or on.shape != (K, R):
            raise DriveError(
                f"tau_m, omega_m, gamma_br: expected shapes (K, {R}, {n}), (K, {R}, {n}), "
                f"(K, {R}), got {tau.shape}, {omega.shape}, {on.shape}"
            )
        k = self.steps
        if k + K > self.capacity:
            raise DriveError(
                f"on_steps: the bank records {self.capacity} steps; steps {k}..{k + K - 1} asked"
            )
        if not kernels.all_finite(tau, omega):
            raise DriveError("tau_m, omega_m: contain NaN or inf")
        if on.dtype != bool:
            if not np.isin(on, (0, 1)).all():
                raise DriveError("gamma_br: every value must be 0 or 1")
            on = on.astype(bool)
        args = (tau, omega, np.ascontiguousarray(on), self.dt, self._bank, *self._record)
        if self._many is None:  # resolved once: every later call has these types
            self._many = compiled_for(kernels.step_bank_many, *args, 0)
        self._many(*args, k)
        return self._robot[0, k : k + K]

    def chunk_hook(self, gamma_br: ArrayLike):
        """The chunked forward loop's ``on_chunk(k0, k1, tau_m, omega_m)`` for this bank:
        steps k0..k1 − 1 through :meth:`on_steps`, with the brake states (N, R) 0/1 of
        the whole run (``gamma_br``) at those steps."""
        on = np.asarray(gamma_br).astype(bool)
        dt = self.dt
        return lambda k0, k1, tau, omega: self.on_steps(k0 * dt, tau, omega, on[k0:k1])

    def _column(self, k: int) -> kernels.TraceRows:
        """The rows of step k (views into the record)."""
        return kernels.TraceRows(
            self._robot[:, k], self._axis[:, k], self._I_avg[k], self._gamma[k]
        )

    def traces(self, t0_s: float = 0.0) -> tuple[PowerTrace, ...]:
        """One :class:`PowerTrace` per robot of the steps recorded so far (from ``t0_s``)."""
        N = self.steps
        if N == 0:
            raise DriveError("traces: no step recorded yet")
        t = t0_s + self.dt * np.arange(N)
        out = []
        for r, state in enumerate(self.bus_states):
            rows = kernels.TraceRows(
                np.ascontiguousarray(self._robot[:, :N, r]),
                np.ascontiguousarray(self._axis[:, :N, r]),
                np.ascontiguousarray(self._I_avg[:N, r]),
                self._gamma[:N, r].copy(),
            )
            if self._avg.running:
                avg = AverageCurrents(rows.I_avg, rows.robot[-1])
            else:
                avg = AverageCurrents(self._avg.I_ph[r].copy(), float(self._avg.I_dc[r]))
            out.append(power_trace(rows, t, self.dt, float(self.W_C0[r]), avg, state))
        return tuple(out)
