"""How well the servos follow the reference, and how the forward run compares with inverse dynamics.

* joint position error e = q − q_ref per axis: maximum and RMS over the run;
* torque saturation: the time each motor runs at its peak torque (the
  actuator's force range, τ_max/(G·η));
* the torque deviation Δτ_i of Meike (11) between the forward run and the
  inverse mode on the same instants, over the program (APPL_RUN):
  Δτ_i = 100 · (1/t ∫|τ_a − τ_b| dt) / (max τ_b − min τ_b);
* the energy of both modes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

#: A motor counts as saturated when |τ_m| is within this fraction of its peak torque.
SATURATION_TOL = 1e-9


class TrackingReport(NamedTuple):
    """Tracking of one robot's forward run; per-axis arrays have shape (n,)."""

    max_error_rad: np.ndarray  #: max |q − q_ref| [rad]
    rms_error_rad: np.ndarray  #: RMS of q − q_ref over the run [rad]
    saturation_s: np.ndarray  #: time at the motor peak torque [s]
    torque_deviation_pct: np.ndarray  #: Δτ of Meike (11), forward vs inverse mode [%]
    E_forward_J: float  #: grid energy of the forward run [J]
    E_inverse_J: float  #: grid energy of the inverse-mode run [J]
    timestep_s: float  #: physics step h [s]
    bandwidth_hz: float = math.nan  #: servo bandwidth f_c [Hz]
    damping_ratio: float = math.nan  #: servo damping ratio ζ
    loop: str = ""  #: "coupled", "recorded" or "chunked"

    @property
    def energy_deviation_pct(self) -> float:
        """100·(E_forward − E_inverse)/E_inverse [%]."""
        return 100.0 * (self.E_forward_J - self.E_inverse_J) / self.E_inverse_J

    def as_dict(self, joint_names: tuple[str, ...]) -> dict:
        """Plain numbers for results.json (per axis by joint name)."""

        def axes(x: np.ndarray) -> dict[str, float]:
            return dict(zip(joint_names, np.asarray(x, dtype=float).tolist(), strict=True))

        return {
            "timestep_s": self.timestep_s,
            "servo": {"bandwidth_hz": self.bandwidth_hz, "damping_ratio": self.damping_ratio},
            "loop": self.loop,
            "max_error_rad": axes(self.max_error_rad),
            "rms_error_rad": axes(self.rms_error_rad),
            "saturation_s": axes(self.saturation_s),
            "torque_deviation_pct": axes(self.torque_deviation_pct),
            "E_forward_J": self.E_forward_J,
            "E_inverse_J": self.E_inverse_J,
            "energy_deviation_pct": self.energy_deviation_pct,
        }


def torque_deviation_pct(
    tau_a: ArrayLike, tau_b: ArrayLike, dt_s: ArrayLike, floor_Nm: ArrayLike = 0.0
) -> np.ndarray:
    """Meike (11) per axis [%]: mean |τ_a − τ_b| over the samples (weights ``dt_s``)
    divided by the range max τ_b − min τ_b (at least ``floor_Nm``), shapes (N, n) → (n,).

    An axis whose range and deviation are both zero deviates by 0 %.
    """
    a, b = np.asarray(tau_a, dtype=float), np.asarray(tau_b, dtype=float)
    w = np.broadcast_to(np.asarray(dt_s, dtype=float), a.shape[:1])
    mean = np.sum(np.abs(a - b) * w[:, None], axis=0) / np.sum(w)
    span = np.maximum(b.max(axis=0) - b.min(axis=0), np.asarray(floor_Nm, dtype=float))
    return np.divide(100.0 * mean, span, out=np.zeros_like(mean), where=span > 0)


def tracking_report(
    q: np.ndarray,
    q_ref: np.ndarray,
    tau_m: np.ndarray,
    tau_peak_Nm: np.ndarray,
    timestep_s: float,
    tau_inverse: np.ndarray,
    program: np.ndarray,
    E_forward_J: float,
    E_inverse_J: float,
    settings=None,
) -> TrackingReport:
    """The report of one robot from a forward run on a uniform grid.

    ``q``, ``q_ref`` (N + 1, n) [rad]; ``tau_m`` (N, n) motor torque over each step
    and ``tau_inverse`` (N, n) the inverse mode's on the same instants [N·m];
    ``tau_peak_Nm`` (n,); ``program`` (N,) bool: the steps of the program
    (APPL_RUN), over which Meike (11) is taken; ``settings``: the
    :class:`~energy_sim.robot.forward.ForwardSettings` used (kept in the report).
    """
    e = np.asarray(q) - np.asarray(q_ref)
    peak = np.asarray(tau_peak_Nm, dtype=float)
    at_peak = np.abs(tau_m) >= peak * (1.0 - SATURATION_TOL)
    rows = np.asarray(program, dtype=bool)
    if not rows.any():
        rows = np.ones(len(tau_m), dtype=bool)
    dev = torque_deviation_pct(tau_m[rows], tau_inverse[rows], timestep_s, 1e-6 * peak)
    return TrackingReport(
        max_error_rad=np.abs(e).max(axis=0),
        rms_error_rad=np.sqrt(np.mean(e * e, axis=0)),
        saturation_s=timestep_s * np.count_nonzero(at_peak, axis=0),
        torque_deviation_pct=dev,
        E_forward_J=float(E_forward_J),
        E_inverse_J=float(E_inverse_J),
        timestep_s=float(timestep_s),
        bandwidth_hz=math.nan if settings is None else settings.servo.bandwidth_hz,
        damping_ratio=math.nan if settings is None else settings.servo.damping_ratio,
        loop="" if settings is None else settings.loop,
    )
