"""Point-to-point motion profiles of Carabin & Scalera (2020), sampled on a grid.

Two rest-to-rest primitives over a path of length L in total time T, with
acceleration time t1 and deceleration time t3:

* ``trapezoidal`` — constant acceleration, cruise, constant deceleration
  (Carabin (5));
* ``cycloidal`` — half-cosine speed ramps with a cruise in between
  (Carabin (6)), continuous acceleration.

Both reach the cruise speed v0 = 2L / (2T − t1 − t3) (Carabin, below (6)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal, NamedTuple

import numpy as np

from energy_sim.checks import MIN_STEP_S, SCHEMA_CONFIG, Limit, check_limits, number
from energy_sim.exceptions import ParameterError, TrajectoryError

ProfileKind = Literal["trapezoidal", "cycloidal"]
PROFILE_KINDS: tuple[str, ...] = ("trapezoidal", "cycloidal")


def cruise_speed(L_m, T_s, t1_s, t3_s):
    """The cruise speed v0 = 2L/(2T − t1 − t3) [m/s] of a trapezoidal or cycloidal move
    (Carabin, below (6)); floats or arrays (the batched axis env)."""
    return 2.0 * L_m / (2.0 * T_s - t1_s - t3_s)


@dataclass(frozen=True)
class PtpProfile:
    """A rest-to-rest move of length ``L_m`` [m or rad] in ``T_s`` [s].

    ``t1_s``/``t3_s`` are the acceleration/deceleration times [s]; they must be
    positive with t1 + t3 <= T. Invalid combinations raise TrajectoryError.
    """

    __pydantic_config__ = SCHEMA_CONFIG
    LIMITS: ClassVar[dict[str, Limit]] = {
        # lower bounds: (7)/(8) divide by t1·t3·(2T − t1 − t3)² (no underflow to 0)
        "L_m": Limit(1e-9, 100.0, "m"),
        "T_s": Limit(1e-6, 1e4, "s"),
        "t1_s": Limit(1e-6, 1e4, "s"),
        "t3_s": Limit(1e-6, 1e4, "s"),
    }

    kind: ProfileKind
    L_m: float
    T_s: float
    t1_s: float
    t3_s: float

    def __post_init__(self) -> None:
        if self.kind not in PROFILE_KINDS:
            raise TrajectoryError(
                f"kind = {self.kind!r}: unknown profile; allowed: {', '.join(PROFILE_KINDS)}"
            )
        try:
            check_limits(self)
        except ParameterError as exc:
            raise TrajectoryError(str(exc)) from None
        if self.t1_s + self.t3_s > self.T_s * (1 + 1e-12):
            raise TrajectoryError(
                f"t1_s + t3_s = {self.t1_s + self.t3_s!r} s exceeds T_s = {self.T_s!r} s: "
                "acceleration and deceleration must fit in the move (t1 + t3 <= T)"
            )

    @property
    def v0(self) -> float:
        """Cruise speed [m/s] (Carabin, below (6))."""
        return cruise_speed(self.L_m, self.T_s, self.t1_s, self.t3_s)

    @property
    def breakpoints(self) -> tuple[float, float, float, float]:
        """Phase boundaries [s]: 0, end of acceleration, start of deceleration, T."""
        return (0.0, self.t1_s, self.T_s - self.t3_s, self.T_s)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at times ``t`` [s], shape (N,) each.

        Times outside [0, T] are clamped (the axis rests before and after); at a
        phase boundary the value of the earlier phase is returned.
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.T_s)
        _, t1, tb, _ = self.breakpoints
        phase = np.where(t <= t1, 0, np.where(t <= tb, 1, 2))
        out = [np.empty_like(t) for _ in range(3)]
        for k in range(3):
            sel = phase == k
            for arr, val in zip(out, self._phase(k, t[sel]), strict=True):
                arr[sel] = val
        return out[0], out[1], out[2]

    def sample(self, dt_s: float, subdivide: int = 1) -> ProfileSamples:
        """Sample each phase on its own uniform grid with step <= ``dt_s``.

        Phase k of duration D gets n = ceil(D/dt)·``subdivide`` steps, so that
        phase boundaries are grid nodes. A boundary node appears twice, with the
        earlier phase's value, then the later phase's (one-sided limits): the
        trapezoidal profile's acceleration jumps there, and this keeps integrals
        over the samples (energy) second-order accurate. ``t`` is non-decreasing.
        ``subdivide = 2`` halves every phase's step exactly (Richardson
        extrapolation of the energy, :func:`energy_sim.axis.study.check_agreement`).
        """
        if not (math.isfinite(dt_s) and MIN_STEP_S <= dt_s <= self.T_s):
            raise TrajectoryError(
                f"dt_s = {dt_s!r}: must be >= {number(MIN_STEP_S)} s and <= T_s = {self.T_s!r} s"
            )
        bp = self.breakpoints
        parts = []
        for k in range(3):
            duration = bp[k + 1] - bp[k]
            if duration <= 0.0:
                continue
            n = max(1, math.ceil(duration / dt_s - 1e-9)) * subdivide
            tk = np.linspace(bp[k], bp[k + 1], n + 1)
            parts.append((tk, *self._phase(k, tk)))
        t, q, qd, qdd = (np.concatenate(col) for col in zip(*parts, strict=True))
        return ProfileSamples(t, q, qd, qdd)

    def _phase(self, k: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.kind == "trapezoidal":
            return _trapezoidal(self, k, t)
        return _cycloidal(self, k, t)


class ProfileSamples(NamedTuple):
    """Sampled motion: time [s], position [m], velocity [m/s], acceleration [m/s²].

    All arrays have shape (N,).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def _trapezoidal(p: PtpProfile, k: int, t: np.ndarray) -> tuple[np.ndarray, ...]:
    # Carabin (5), written with t_a = t1 and t_b = T - t3; a1 = v0/t1, a2 = v0/t3.
    v0, t1, t3, T = p.v0, p.t1_s, p.t3_s, p.T_s
    a1, a2 = v0 / t1, v0 / t3
    one = np.ones_like(t)
    if k == 0:
        return 0.5 * a1 * t**2, a1 * t, a1 * one
    if k == 1:
        return 0.5 * a1 * t1**2 + v0 * (t - t1), v0 * one, 0.0 * one
    return p.L_m - 0.5 * a2 * (T - t) ** 2, a2 * (T - t), -a2 * one


def _cycloidal(p: PtpProfile, k: int, t: np.ndarray) -> tuple[np.ndarray, ...]:
    # Carabin (6): w1 = pi/t1, w3 = pi/t3, t' = t - T + t3.
    v0, t1, t3, T = p.v0, p.t1_s, p.t3_s, p.T_s
    if k == 0:
        w1 = math.pi / t1
        return (
            0.5 * v0 * (t - np.sin(w1 * t) / w1),
            0.5 * v0 * (1 - np.cos(w1 * t)),
            0.5 * v0 * w1 * np.sin(w1 * t),
        )
    if k == 1:
        return v0 * (t - 0.5 * t1), v0 * np.ones_like(t), np.zeros_like(t)
    w3, tp = math.pi / t3, t - (T - t3)
    return (
        v0 * (T - 0.5 * t1 - t3) + 0.5 * v0 * (tp + np.sin(w3 * tp) / w3),
        0.5 * v0 * (1 + np.cos(w3 * tp)),
        -0.5 * v0 * w3 * np.sin(w3 * tp),
    )


@dataclass(frozen=True)
class RuckigProfile:
    """A Ruckig jerk-limited rest-to-rest move over ``L_m`` at override ``beta``.

    Limits are the axis's speed [m/s], acceleration [m/s²] and jerk [m/s³];
    the override scales them as v·β, a·β², j·β³, so the move is the β = 1 move
    in slow motion, T = T_O/β (Meike (1), (36)).
    """

    L_m: float
    v_max: float
    a_max: float
    j_max: float
    beta: float = 1.0
    kind: str = "ruckig"

    def __post_init__(self) -> None:
        from energy_sim.motion.trajectory import AxisLimits, check_override, plan_ptp

        if not (math.isfinite(self.L_m) and self.L_m > 0):
            raise TrajectoryError(f"L_m = {self.L_m!r}: must be a number > 0")
        limits = AxisLimits((self.v_max,), (self.a_max,), (self.j_max,))
        check_override(self.beta, "beta")
        object.__setattr__(self, "_move", plan_ptp([0.0], [self.L_m], limits, self.beta, "axis"))

    @property
    def T_s(self) -> float:
        """Move time [s]."""
        return self._move.duration_s  # type: ignore[attr-defined]

    def sample(self, dt_s: float) -> ProfileSamples:
        """Uniform grid from 0 to T with step <= ``dt_s`` (continuous acceleration)."""
        T = self.T_s
        if not (math.isfinite(dt_s) and MIN_STEP_S <= dt_s <= T):
            raise TrajectoryError(
                f"dt_s = {dt_s!r}: must be >= {number(MIN_STEP_S)} s and <= T = {T!r} s"
            )
        t = np.linspace(0.0, T, max(1, math.ceil(T / dt_s - 1e-9)) + 1)
        q, qd, qdd = self._move.evaluate(t)  # type: ignore[attr-defined]
        return ProfileSamples(t, q[:, 0], qd[:, 0], qdd[:, 0])
