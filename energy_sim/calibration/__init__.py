"""Calibration: fit a scenario's uncertain values to measured power logs or published numbers.

``kind: calibration`` scenarios (schema :mod:`energy_sim.scenario.calibration`)
name a base scenario, the data and the keys to fit. :func:`build_calibration`
resolves them (:mod:`.build`; the problem and its result in :mod:`.setup`);
:class:`~energy_sim.calibration.model.ScenarioModel` evaluates the base at
fitted values without re-running MuJoCo where the mechanics are unchanged;
:mod:`.grid` puts logs and traces on common windows; :mod:`.fit` fits (scipy
least squares, optionally CMA-ES) and flags what the data cannot tell apart.
See docs/calibration.md.
"""

from energy_sim.calibration.build import build_calibration
from energy_sim.calibration.fit import FitResult, ParameterFit
from energy_sim.calibration.setup import CalibrationResult, CalibrationSetup

__all__ = (
    "CalibrationResult",
    "CalibrationSetup",
    "FitResult",
    "ParameterFit",
    "build_calibration",
)
