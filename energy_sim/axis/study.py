"""Minimum-energy point-to-point motion of the axis: Carabin's "Test T" and "Test t1".

* Test T: total time T free, t1 = t3 = ratio·T fixed (Carabin uses T/3).
* Test t1: t1 = t3 free, T fixed.

Each test is solved twice, from the closed form (7)/(8) and from the MuJoCo
simulation, for every profile kind; energies are per round trip, as in
Carabin Table 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from energy_sim.axis.closed_form import round_trip_energy
from energy_sim.axis.model import AxisMotionLimits, CartesianAxis
from energy_sim.axis.profiles import PtpProfile, RuckigProfile
from energy_sim.checks import SCHEMA_CONFIG
from energy_sim.exceptions import ParameterError
from energy_sim.optimize import grid_minimum


def _check_range(name: str, lo_hi: tuple[float, float], upper: float | None = None) -> None:
    lo, hi = lo_hi
    if not (0 < lo < hi) or (upper is not None and hi > upper):
        allowed = f"0 < low < high <= {upper}" if upper is not None else "0 < low < high"
        raise ParameterError(f"{name} = {list(lo_hi)!r}: must satisfy {allowed}")


@dataclass(frozen=True)
class TestTConfig:
    """Test T: search range of T [s] and the fixed ratio t1/T = t3/T."""

    __pydantic_config__ = SCHEMA_CONFIG
    __test__ = False  # not a pytest class

    T_range_s: tuple[float, float] = (0.7, 2.0)  # Carabin Figs. 3a/4a
    t1_over_T: float = 1.0 / 3.0  # Carabin Sec. 4.1: t1 = t3 = T/3
    compare_T_s: float = 0.7  # "worst case" of Carabin's 27.5 % / 33.6 % reduction
    points: int = 27  # curve samples (Carabin plots 0.7..2.0 s in 0.05 s steps)

    def __post_init__(self) -> None:
        _check_range("T_range_s", self.T_range_s)
        if not 0 < self.t1_over_T <= 0.5:
            raise ParameterError(f"t1_over_T = {self.t1_over_T!r}: must be in (0, 0.5]")
        if not self.compare_T_s > 0:
            raise ParameterError(f"compare_T_s = {self.compare_T_s!r} s: must be > 0")
        if not 3 <= self.points <= 2000:
            raise ParameterError(f"points = {self.points!r}: must be in [3, 2000]")


@dataclass(frozen=True)
class TestT1Config:
    """Test t1: fixed T [s] and the search range of t1/T = t3/T."""

    __pydantic_config__ = SCHEMA_CONFIG
    __test__ = False

    T_s: float = 1.0  # Carabin Sec. 4.1
    t1_over_T_range: tuple[float, float] = (0.25, 0.50)  # Carabin Figs. 3b/4b
    compare_t1_over_T: float = 0.45  # Carabin's 4.7 % / 3.5 % reduction reference
    points: int = 26

    def __post_init__(self) -> None:
        if not self.T_s > 0:
            raise ParameterError(f"T_s = {self.T_s!r} s: must be > 0")
        _check_range("t1_over_T_range", self.t1_over_T_range, upper=0.5)
        if not 0 < self.compare_t1_over_T <= 0.5:
            raise ParameterError(
                f"compare_t1_over_T = {self.compare_t1_over_T!r}: must be in (0, 0.5]"
            )
        if not 3 <= self.points <= 2000:
            raise ParameterError(f"points = {self.points!r}: must be in [3, 2000]")


class Optimum(NamedTuple):
    """Minimiser ``x`` (T [s] or t1/T [-]) and round-trip energy [J]."""

    x: float
    E_J: float
    at_bound: bool  # the minimum lies on the search range's edge


class Curve(NamedTuple):
    """Energy per round trip [J] over a grid ``x``: closed form and simulation."""

    x: np.ndarray
    closed_J: np.ndarray
    sim_J: np.ndarray


@dataclass(frozen=True)
class TestResult:
    """One test for one profile kind; ``closed`` is None where no closed form exists."""

    __test__ = False

    closed: Optimum | None
    sim: Optimum
    curve: Curve
    compare_x: float
    compare_closed_J: float
    compare_sim_J: float

    def reduction_pct(self, source: str = "sim") -> float:
        """Saving of the optimum against the comparison point [%] (NaN if undefined)."""
        if source == "sim":
            opt, ref = self.sim.E_J, self.compare_sim_J
        else:
            opt = self.closed.E_J if self.closed is not None else math.nan
            ref = self.compare_closed_J
        return 100.0 * (1.0 - opt / ref)


@dataclass(frozen=True)
class AxisStudy:
    """Both tests for every profile kind; ``regenerative`` tells the accounting.

    The ``ruckig`` kind has no t1 parameter and no closed form: it appears in
    ``test_T`` only, simulated, with T = T_O/β for overrides β in (0, 1].
    """

    L_m: float
    dt_s: float
    regenerative: bool
    test_T: dict[str, TestResult] = field(default_factory=dict)
    test_t1: dict[str, TestResult] = field(default_factory=dict)
    ruckig_T_min_s: float | None = None  # T_O, the ruckig move at β = 1


def run_axis_study(
    axis: CartesianAxis,
    kinds: tuple[str, ...],
    L_m: float,
    dt_s: float,
    test_T: TestTConfig,
    test_t1: TestT1Config,
    regenerative: bool = True,
    progress: Callable[[str], None] | None = None,
    ruckig_limits: AxisMotionLimits | None = None,
) -> AxisStudy:
    """Solve Test T and Test t1 for each profile kind, closed form and simulation."""
    grid_T = np.linspace(*test_T.T_range_s, test_T.points)
    T_min = None
    study_T: dict[str, TestResult] = {}
    study_t1: dict[str, TestResult] = {}
    for kind in kinds:
        if progress:
            progress(f"{kind}: Test T")
        if kind == "ruckig":
            lim = ruckig_limits or AxisMotionLimits.from_drive(axis.params)
            T_min = RuckigProfile(L_m, lim.v_max_m_s, lim.a_max_m_s2, lim.j_max_m_s3).T_s
            study_T[kind] = _solve_ruckig(axis, L_m, lim, T_min, grid_T, test_T, dt_s, regenerative)
            continue
        r = test_T.t1_over_T

        def prof_T(T: float, kind: str = kind, r: float = r) -> PtpProfile:
            return PtpProfile(kind, L_m, T, r * T, r * T)

        study_T[kind] = _solve(axis, prof_T, grid_T, test_T.compare_T_s, dt_s, regenerative)
        if progress:
            progress(f"{kind}: Test t1")
        T = test_t1.T_s

        def prof_t1(x: float, kind: str = kind, T: float = T) -> PtpProfile:
            return PtpProfile(kind, L_m, T, x * T, x * T)

        study_t1[kind] = _solve(
            axis,
            prof_t1,
            np.linspace(*test_t1.t1_over_T_range, test_t1.points),
            test_t1.compare_t1_over_T,
            dt_s,
            regenerative,
        )
    return AxisStudy(L_m, dt_s, regenerative, study_T, study_t1, T_min)


def simulated_round_trip_J(
    axis: CartesianAxis, profile: PtpProfile | RuckigProfile, dt_s: float, regenerative: bool = True
) -> float:
    """Round-trip energy [J] from the MuJoCo simulation of both moves."""
    out, back = axis.round_trip(profile.sample(dt_s))
    return out.energy_J(regenerative) + back.energy_J(regenerative)


def _solve(
    axis: CartesianAxis,
    make: Callable[[float], PtpProfile],
    grid: np.ndarray,
    compare_x: float,
    dt_s: float,
    regenerative: bool,
) -> TestResult:
    def closed(x: float) -> float:
        return round_trip_energy(make(x), axis.params)

    def sim(x: float) -> float:
        return simulated_round_trip_J(axis, make(x), dt_s, regenerative)

    closed_curve = np.array([closed(x) for x in grid])
    sim_curve = np.array([sim(x) for x in grid])
    return TestResult(
        closed=minimise_on_grid(closed, grid, closed_curve),
        sim=minimise_on_grid(sim, grid, sim_curve),
        curve=Curve(grid, closed_curve, sim_curve),
        compare_x=compare_x,
        compare_closed_J=closed(compare_x),
        compare_sim_J=sim(compare_x),
    )


def _solve_ruckig(
    axis: CartesianAxis,
    L_m: float,
    lim: AxisMotionLimits,
    T_min: float,
    grid: np.ndarray,
    cfg: TestTConfig,
    dt_s: float,
    regenerative: bool,
) -> TestResult:
    """Test T for the Ruckig move: T = T_O/β, so only T >= T_O is reachable."""

    def sim(T: float) -> float:
        prof = RuckigProfile(
            L_m, lim.v_max_m_s, lim.a_max_m_s2, lim.j_max_m_s3, min(1.0, T_min / T)
        )
        return simulated_round_trip_J(axis, prof, dt_s, regenerative)

    valid = grid[grid >= T_min]
    if len(valid) < 3:
        raise ParameterError(
            f"test_T.T_range_s = {list(cfg.T_range_s)!r}: the ruckig move takes at least "
            f"{T_min:.3f} s at override 1; the range needs 3 grid points above it"
        )
    sim_valid = np.array([sim(T) for T in valid])
    sim_curve = np.full(len(grid), math.nan)
    sim_curve[grid >= T_min] = sim_valid
    compare = cfg.compare_T_s if cfg.compare_T_s >= T_min else float(valid[0])
    return TestResult(
        closed=None,
        sim=minimise_on_grid(sim, valid, sim_valid),
        curve=Curve(grid, np.full(len(grid), math.nan), sim_curve),
        compare_x=compare,
        compare_closed_J=math.nan,
        compare_sim_J=sim(compare),
    )


def minimise_on_grid(
    f: Callable[[float], float], grid: np.ndarray, values: np.ndarray, xatol: float = 1e-5
) -> Optimum:
    """Global minimum of ``f`` over [grid[0], grid[-1]] from its grid values, refined by Brent.

    :func:`energy_sim.optimize.grid_minimum` with one candidate.
    """
    m = grid_minimum(f, grid, values, xatol=xatol, name="E")
    return Optimum(m.x, m.fx, m.at_bound)


@dataclass(frozen=True)
class AxisSetup:
    """An axis study ready to run (what a ``cartesian_axis`` scenario builds)."""

    axis: CartesianAxis
    kinds: tuple[str, ...]
    L_m: float
    dt_s: float
    test_T: TestTConfig = TestTConfig()
    test_t1: TestT1Config = TestT1Config()
    regenerative: bool = True
    ruckig_limits: AxisMotionLimits | None = None

    def profile(self, test: str, kind: str, x: float) -> PtpProfile | RuckigProfile:
        """Profile ``kind`` of ``test`` at x (Test T: T [s]; Test t1: t1/T), as the study has it.

        Test T: t1 = t3 = ratio·T; for ``ruckig`` T = T_O/β, so β = T_O/T (at most 1).
        Test t1: t1 = t3 = x·T at the fixed T.
        """
        if test == "test_T":
            if kind == "ruckig":
                lim = self.ruckig_limits or AxisMotionLimits.from_drive(self.axis.params)
                T_min = RuckigProfile(self.L_m, lim.v_max_m_s, lim.a_max_m_s2, lim.j_max_m_s3).T_s
                beta = min(1.0, T_min / x)
                return RuckigProfile(self.L_m, lim.v_max_m_s, lim.a_max_m_s2, lim.j_max_m_s3, beta)
            r = self.test_T.t1_over_T
            return PtpProfile(kind, self.L_m, x, r * x, r * x)
        if test == "test_t1":
            T = self.test_t1.T_s
            return PtpProfile(kind, self.L_m, T, x * T, x * T)
        raise ParameterError(f"test = {test!r}: allowed: test_T, test_t1")

    def run(self, progress: Callable[[str], None] | None = None) -> AxisStudy:
        """:func:`run_axis_study` with this setup."""
        return run_axis_study(
            self.axis,
            self.kinds,
            self.L_m,
            self.dt_s,
            self.test_T,
            self.test_t1,
            regenerative=self.regenerative,
            progress=progress,
            ruckig_limits=self.ruckig_limits,
        )
