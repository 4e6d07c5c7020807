"""A calibration ready to run: the base scenario, the keys, the logs, the targets.

:func:`build_calibration` resolves a ``kind: calibration`` scenario against its
base: the base file is loaded and validated, every key is expanded and checked
(a key may name a default), the start values and bounds are checked, the logs
are read and checked to cover the run, and the targets are checked against the
base's robots. Every problem is one :class:`~energy_sim.exceptions.ScenarioError`
line naming the calibration file, the key path, the value and what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from energy_sim.calibration.fit import FitResult, ParameterFit, fit
from energy_sim.calibration.grid import log_means, model_means, window_edges
from energy_sim.calibration.model import OPTIMISED, Outputs, ScenarioModel, SimulatedLog
from energy_sim.exceptions import DataError, ScenarioError
from energy_sim.io.power_log import PowerLog, read_power_log
from energy_sim.scenario import Scenario, load_scenario
from energy_sim.scenario.base import read_yaml
from energy_sim.scenario.calibration import CELL_QUANTITIES, PROGRAM_QUANTITIES
from energy_sim.scenario.edit import KeyPathError, expand_key, unshared, value_at

#: Default uncertainty of a target, by quantity (docs/calibration.md): a share of
#: |value| for energies and powers, absolute for changes [points] and β [-].
DEFAULT_SIGMA: dict[str, tuple[str, float]] = {
    "E_ref_kJ": ("relative", 0.01),
    "E_kJ": ("relative", 0.01),
    "E_ac_kJ": ("relative", 0.01),
    "mean_P_W": ("relative", 0.01),
    "change_pct": ("absolute", 0.5),
    "beta_opt": ("absolute", 0.02),
}
#: Default uncertainty of a log's window mean: this share of the log's mean power.
LOG_SIGMA_SHARE = 0.01
#: Default half-width of a log's fitted time shift, in its sample intervals: covers a
#: stamp at the start, middle or end of an averaging interval, or an instant reading.
ALIGN_INTERVALS = 2.0


@dataclass(frozen=True)
class Parameter:
    """One fitted value: the user's key, the concrete paths it sets, bounds and start."""

    key: str
    paths: tuple[tuple[str | int, ...], ...]
    min: float
    max: float
    start: float


@dataclass(frozen=True)
class LogData:
    """One measured log on its windows: the spec, the log, robot index, strategy, means."""

    index: int
    spec: Any  #: MeasuredLogSpec
    path: Path
    log: PowerLog
    robot: int | None  #: index of the robot in the cell (None: robot program)
    strategy: str | None
    edges: np.ndarray  #: window edges [s] from the run's start, (K + 1,)
    measured: np.ndarray  #: measured window means [W], (K,)
    sigma_W: float
    align_s: float  #: the time shift is fitted within ±align_s [s] (0: not fitted)

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.edges)

    def model_means(self, sim: SimulatedLog, shift_s: float) -> np.ndarray:
        """The simulated run's window means [W] as this log shows them, run ``shift_s`` later."""
        stamps = self.log.t - self.spec.t0_s
        return model_means(sim.t, sim.dt, sim.P_ac, self.edges, shift_s, self.spec.samples, stamps)


@dataclass(frozen=True)
class Target:
    """One target: the spec, the robot index (None: the cell or the program), its σ."""

    index: int
    spec: Any  #: TargetSpec
    robot: int | None
    sigma: float

    @property
    def needs_study(self) -> bool:
        """β_opt is needed (a β_opt target, or an O4-O6 energy)."""
        return self.spec.quantity == "beta_opt" or self.spec.strategy in OPTIMISED


@dataclass
class CalibrationResult:
    """A finished calibration: the fit, the model before and after, the fitted scenario."""

    setup: CalibrationSetup
    fit: FitResult
    before: Outputs
    after: Outputs
    data_after: dict[str, Any]  #: the base scenario's data with the fitted values

    @property
    def values(self) -> np.ndarray:
        """The fitted values of the keys (without the logs' time shifts)."""
        return self.fit.x[: len(self.setup.parameters)]

    @property
    def value_fits(self) -> tuple[ParameterFit, ...]:
        """The keys' results (the logs' time shifts are in :attr:`shift_fits`)."""
        return self.fit.parameters[: len(self.setup.parameters)]

    @property
    def shift_fits(self) -> dict[int, ParameterFit]:
        """{log index: its fitted time shift [s]} for the logs with ``align_s`` > 0."""
        fits = self.fit.parameters[len(self.setup.parameters) :]
        return dict(zip(self.setup.aligned, fits, strict=True))

    def rms_W(self, outputs: Outputs) -> float | None:
        """Duration-weighted RMS of (model − measured) window means over all logs [W]."""
        logs = self.setup.logs
        if not logs:
            return None
        sq = sum(
            float(np.sum(lg.widths * (m - lg.measured) ** 2))
            for lg, m in zip(logs, outputs.log_means, strict=True)
        )
        return math.sqrt(sq / sum(float(np.sum(lg.widths)) for lg in logs))

    def energy_error_pct(self, outputs: Outputs) -> float | None:
        """(model − measured) energy over all logs' windows [%] of the measured."""
        logs = self.setup.logs
        if not logs:
            return None
        E_m = sum(float(np.sum(lg.widths * lg.measured)) for lg in logs)
        E_s = sum(
            float(np.sum(lg.widths * m)) for lg, m in zip(logs, outputs.log_means, strict=True)
        )
        return 100.0 * (E_s - E_m) / E_m


@dataclass
class CalibrationSetup:
    """Everything a calibration needs; :meth:`run` fits and returns the result."""

    scenario: Scenario  #: the calibration scenario
    base: Scenario  #: the base scenario it fits
    base_text: str  #: the base file's text (calibrated.yaml edits it)
    parameters: tuple[Parameter, ...]
    logs: tuple[LogData, ...]
    targets: tuple[Target, ...]
    model: ScenarioModel
    settings: Any = field(repr=False)  #: FitSpec

    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def x0(self) -> np.ndarray:
        """The start values of the keys."""
        return np.array([p.start for p in self.parameters])

    @property
    def aligned(self) -> tuple[int, ...]:
        """Indices of the logs whose time shift is fitted."""
        return tuple(i for i, lg in enumerate(self.logs) if lg.align_s > 0)

    def vector(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """The fit's start, min, max and names: the keys, then the aligned logs' shifts [s]."""
        a = [self.logs[i].align_s for i in self.aligned]
        start = np.concatenate([self.x0, np.zeros(len(a))])
        lo = np.concatenate([[p.min for p in self.parameters], -np.array(a)])
        hi = np.concatenate([[p.max for p in self.parameters], np.array(a)])
        names = [p.key for p in self.parameters] + [
            f"measured[{i}].time_shift_s" for i in self.aligned
        ]
        return start, lo, hi, names

    def outputs_at(self, v: np.ndarray) -> Outputs:
        """The model at the fit vector ``v`` (values, then shifts): targets and log means.

        The model runs once per set of values; a change of the shifts alone
        only moves the simulated runs against the logs' windows.
        """
        n = len(self.parameters)
        x = np.asarray(v[:n], dtype=float)
        key = x.tobytes()
        out = self._cache.get(key)
        if out is None:
            out = self.model.evaluate(x)
            self._cache.clear()
            self._cache[key] = out
        shifts = dict(zip(self.aligned, np.asarray(v[n:], dtype=float), strict=True))
        means = tuple(
            lg.model_means(sim, float(shifts.get(i, 0.0)))
            for i, (lg, sim) in enumerate(zip(self.logs, out.logs, strict=True))
        )
        return out._replace(log_means=means)

    def residuals(self, outputs: Outputs) -> np.ndarray:
        """Weighted, normalised residuals: (model − data)·weight/σ, logs first, then targets.

        A window shorter than the others counts by √(its share of a full window).
        """
        parts = []
        for lg, m in zip(self.logs, outputs.log_means, strict=True):
            scale = np.sqrt(lg.widths / self.settings.window_s) * lg.spec.weight / lg.sigma_W
            parts.append((m - lg.measured) * scale)
        for t, value in zip(self.targets, outputs.targets, strict=True):
            parts.append(np.array([(value - t.spec.value) * t.spec.weight / t.sigma]))
        return np.concatenate(parts) if parts else np.zeros(0)

    def run(self, progress: Callable[[str], None] | None = None) -> CalibrationResult:
        """Fit the parameters; the model before (at the starts) and after (fitted)."""
        start, lo, hi, names = self.vector()
        before = self.outputs_at(start)
        result = fit(
            lambda v: self.residuals(self.outputs_at(v)),
            lo,
            hi,
            start,
            self.settings,
            names,
            progress,
        )
        after = self.outputs_at(result.x)
        n = len(self.parameters)
        return CalibrationResult(self, result, before, after, self.model.data_at(result.x[:n]))


def build_calibration(scenario: Scenario) -> CalibrationSetup:
    """``kind: calibration`` → :class:`CalibrationSetup` (the base built once)."""
    spec = scenario.spec
    if spec.kind != "calibration":
        raise ScenarioError(f"{scenario.path}: kind = {spec.kind!r}: needs kind 'calibration'")
    src = str(scenario.path)
    if spec.fit.method == "cma":
        try:
            import cma  # noqa: F401
        except ImportError:
            raise ScenarioError(
                f"{src}: fit.method = 'cma': needs the optional package cma "
                "(pip install 'energy_sim[calibration]'), or use method: least_squares"
            ) from None
    base_path = scenario.resolve(spec.scenario)
    if base_path == scenario.path:
        raise ScenarioError(f"{src}: scenario = {spec.scenario!r}: names the calibration itself")
    if not base_path.is_file():
        raise ScenarioError(f"{src}: scenario = {spec.scenario!r}: file not found at {base_path}")
    try:
        base = load_scenario(base_path)
    except ScenarioError as exc:
        raise ScenarioError(f"{src}: scenario = {spec.scenario!r}: {exc}") from None
    kind = base.spec.kind
    if kind not in ("robot_program", "welding_cell"):
        raise ScenarioError(
            f"{src}: scenario = {spec.scenario!r}: kind {kind!r} cannot be calibrated; "
            "allowed: robot_program, welding_cell"
        )
    data = unshared(read_yaml(base_path))
    parameters = tuple(_parameter(src, i, p, base.spec) for i, p in enumerate(spec.parameters))
    owner: dict[tuple, int] = {}
    for i, p in enumerate(parameters):
        for path in p.paths:
            if path in owner:
                raise ScenarioError(
                    f"{src}: parameters[{i}].key = {p.key!r}: sets {'.'.join(map(str, path))}, "
                    f"which parameters[{owner[path]}] sets too"
                )
            owner[path] = i
    robots = list(base.spec.robots) if kind == "welding_cell" else []
    targets = tuple(_target(src, i, t, kind, robots) for i, t in enumerate(spec.targets))
    model = ScenarioModel(base, data, parameters, (), targets, src)
    _check_bounds(src, model, parameters)  # before the base is built (MuJoCo)
    durations = model.run_duration_s()
    logs = tuple(
        _log(scenario, i, lg, kind, robots, durations, spec.fit.window_s)
        for i, lg in enumerate(spec.measured)
    )
    model.logs = logs
    setup = CalibrationSetup(
        scenario,
        base,
        base_path.read_text(encoding="utf-8"),
        parameters,
        logs,
        targets,
        model,
        spec.fit,
    )
    return setup


def _parameter(src: str, i: int, p, base_spec) -> Parameter:
    where = f"{src}: parameters[{i}]"
    try:
        paths = tuple(expand_key(base_spec, p.key))
    except KeyPathError as exc:
        raise ScenarioError(f"{where}.key = {p.key!r}: {exc}") from None
    values = [float(value_at(base_spec, path)) for path in paths]
    if p.start is not None:
        start = float(p.start)
    elif len(set(values)) == 1:
        start = values[0]
    else:
        shown = ", ".join(
            f"{'.'.join(map(str, path))} = {v:g}" for path, v in zip(paths, values, strict=True)
        )
        raise ScenarioError(
            f"{where}.key = {p.key!r}: the places it names differ ({shown}); "
            "give start: (the one value they will share)"
        )
    if not p.min <= start <= p.max:
        raise ScenarioError(
            f"{where}: start = {start!r} (the base scenario's value) lies outside "
            f"[min, max] = [{p.min!r}, {p.max!r}]; widen the bounds or give start:"
        )
    return Parameter(p.key, paths, float(p.min), float(p.max), start)


def _robot_index(where: str, name: str | None, robots: list[str], required: bool) -> int | None:
    if name is None:
        if required:
            raise ScenarioError(
                f"{where}.robot: required for a welding cell; allowed: {', '.join(robots)}"
            )
        return None
    if name not in robots:
        raise ScenarioError(
            f"{where}.robot = {name!r}: unknown robot; allowed: {', '.join(robots)}"
        )
    return robots.index(name)


def _target(src: str, i: int, t, kind: str, robots: list[str]) -> Target:
    where = f"{src}: targets[{i}]"
    allowed = CELL_QUANTITIES if kind == "welding_cell" else PROGRAM_QUANTITIES
    if t.quantity not in allowed:
        raise ScenarioError(
            f"{where}.quantity = {t.quantity!r}: not a quantity of a {kind}; "
            f"allowed: {', '.join(allowed)}"
        )
    k = None
    if kind == "welding_cell":
        k = _robot_index(where, t.robot, robots, required=t.quantity == "beta_opt")
    if t.quantity == "beta_opt":
        from energy_sim.cell.study import BRAKE_DELAYS_S

        if not any(math.isclose(t.T_b_s, T) for T in BRAKE_DELAYS_S):
            raise ScenarioError(
                f"{where}.T_b_s = {t.T_b_s!r}: the strategies' brake delays are "
                + ", ".join(f"{T:g}" for T in BRAKE_DELAYS_S)
            )
        t = t.model_copy(
            update={"T_b_s": next(T for T in BRAKE_DELAYS_S if math.isclose(t.T_b_s, T))}
        )
    how, amount = DEFAULT_SIGMA[t.quantity]
    sigma = t.sigma
    if sigma is None:
        sigma = amount * abs(t.value) if how == "relative" else amount
        if sigma == 0:
            raise ScenarioError(f"{where}: value = 0 needs an explicit sigma:")
    return Target(i, t, k, float(sigma))


def _log(scenario: Scenario, i: int, lg, kind: str, robots, durations, window_s) -> LogData:
    src = str(scenario.path)
    where = f"{src}: measured[{i}]"
    k, strategy = None, None
    if kind == "welding_cell":
        k = _robot_index(where, lg.robot, robots, required=True)
        if lg.strategy is None:
            raise ScenarioError(
                f"{where}.strategy: required for a welding cell (O1-O6, the run the log shows)"
            )
        strategy = lg.strategy
    else:
        for name in ("robot", "strategy", "beta"):
            if getattr(lg, name) is not None:
                raise ScenarioError(
                    f"{where}.{name} = {getattr(lg, name)!r}: only used in a welding cell"
                )
    path = scenario.resolve(lg.power_csv)
    try:
        log = read_power_log(path)
        edges = window_edges(durations[k], window_s)
        if window_s < log.interval_s:
            raise DataError(
                f"fit.window_s = {window_s!r} s is shorter than the log's sample interval "
                f"{log.interval_s:.4g} s"
            )
        measured = log_means(log, lg.t0_s, edges, lg.samples)
    except DataError as exc:
        raise ScenarioError(f"{where}.power_csv = {lg.power_csv!r}: {exc}") from None
    sigma = lg.sigma_W
    if sigma is None:
        mean = float(np.sum(np.diff(edges) * measured) / edges[-1])
        sigma = max(LOG_SIGMA_SHARE * abs(mean), 1e-3)
    align = ALIGN_INTERVALS * log.interval_s if lg.align_s is None else float(lg.align_s)
    return LogData(i, lg, path, log, k, strategy, edges, measured, float(sigma), align)


def _check_bounds(src: str, model: ScenarioModel, parameters: tuple[Parameter, ...]) -> None:
    """Every parameter at its min and at its max (others at start) gives a valid scenario."""
    x0 = np.array([p.start for p in parameters])
    for j, p in enumerate(parameters):
        for bound in ("min", "max"):
            x = x0.copy()
            x[j] = getattr(p, bound)
            problem = model.problem_at(x)
            if problem is not None:
                raise ScenarioError(
                    f"{src}: parameters[{j}].{bound} = {float(x[j])!r}: the base scenario is "
                    f"invalid there ({problem}); narrow the bounds"
                )
