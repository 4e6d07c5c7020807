"""Motion: Ruckig point-to-point moves, robot programs, process-state signals.

:mod:`.trajectory` (Ruckig behind one module, override β as exact time
scaling), :mod:`.program` (programs → timed segments → the sampled
:class:`~energy_sim.motion.program.Motion`), :mod:`.signals` (t_c, t_h and
standstills from APPL_RUN / IN_HOME / STOPPED, Meike Fig. 6).
"""

from energy_sim.motion.program import (
    HomeStep,
    Motion,
    PayloadStep,
    ProgramPlan,
    ProgramSpec,
    ProgramTimings,
    PtpStep,
    Segment,
    StandstillStep,
    plan,
)
from energy_sim.motion.signals import timings_from_signals
from energy_sim.motion.trajectory import AxisLimits, PtpMove, check_override, plan_ptp

__all__ = (
    "AxisLimits",
    "HomeStep",
    "Motion",
    "PayloadStep",
    "ProgramPlan",
    "ProgramSpec",
    "ProgramTimings",
    "PtpMove",
    "PtpStep",
    "Segment",
    "StandstillStep",
    "check_override",
    "plan",
    "plan_ptp",
    "timings_from_signals",
)
