"""energy_sim: electrical energy of industrial robot cells, simulated in MuJoCo."""

from energy_sim.axis_closed_form import coefficients, move_energy, round_trip_energy
from energy_sim.axis_study import AxisStudy, TestT1Config, TestTConfig, run_axis_study
from energy_sim.cartesian_axis import AxisParams, CartesianAxis, MoveResult
from energy_sim.exceptions import (
    DriveError,
    EnergySimError,
    ModelError,
    ParameterError,
    ScenarioError,
    TrajectoryError,
)
from energy_sim.profiles import ProfileSamples, PtpProfile
from energy_sim.scenario import Scenario, load_scenario

__version__ = "0.1.0"

__all__ = (
    "AxisParams",
    "AxisStudy",
    "CartesianAxis",
    "DriveError",
    "EnergySimError",
    "ModelError",
    "MoveResult",
    "ParameterError",
    "ProfileSamples",
    "PtpProfile",
    "Scenario",
    "ScenarioError",
    "TestT1Config",
    "TestTConfig",
    "TrajectoryError",
    "__version__",
    "coefficients",
    "load_scenario",
    "move_energy",
    "round_trip_energy",
    "run_axis_study",
)
