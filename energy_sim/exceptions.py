"""One exception tree for the whole package.

Every message names the offending field, the value it had and what is allowed,
so that the command line can print it as one line (exit status 2) and a
library user can read it without a traceback.
"""

from __future__ import annotations


class EnergySimError(Exception):
    """Base class of every error raised on purpose by energy_sim."""


class ScenarioError(EnergySimError):
    """A scenario file is missing, malformed, or has invalid values."""


class ParameterError(EnergySimError, ValueError):
    """A physical parameter is outside its allowed range (API or scenario).

    Subclasses ``ValueError`` so that pydantic validators wrap it with the key
    path of the scenario field that carried the value.
    """


class ModelError(EnergySimError):
    """An MJCF model is missing, does not compile, or lacks a named element."""


class TrajectoryError(EnergySimError):
    """A motion profile or trajectory cannot be generated as asked."""


class DataError(EnergySimError):
    """A measured data file (e.g. a process-state log) is malformed."""


class OutputError(EnergySimError):
    """The output folder cannot be written safely."""


class DriveError(EnergySimError):
    """The electrical drive chain was fed inconsistent inputs (shapes, steps)."""


class ResourceError(EnergySimError):
    """A scenario needs more samples (memory, time) than the documented limit.

    The limit is a parameter of the builders (``max_samples``) and the
    command line's ``--max-samples``; see docs/reliability.md.
    """


class ConsistencyError(EnergySimError):
    """Two independent computations of one number disagree beyond their stated tolerance.

    E.g. the axis's closed form (Carabin (7)/(8)) and its MuJoCo simulation, or
    a cell robot's energy from the β identity and from a fresh re-simulation.
    Raised instead of printing both: a disagreement is a model fault (an MJCF
    that is not the parameters' axis, a limit force, a broken identity).
    """
