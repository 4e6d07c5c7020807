"""energy_sim: electrical energy of industrial robot cells, simulated in MuJoCo."""

from energy_sim.exceptions import (
    DriveError,
    EnergySimError,
    ModelError,
    ParameterError,
    ScenarioError,
    TrajectoryError,
)

__version__ = "0.1.0"

__all__ = (
    "DriveError",
    "EnergySimError",
    "ModelError",
    "ParameterError",
    "ScenarioError",
    "TrajectoryError",
    "__version__",
)
