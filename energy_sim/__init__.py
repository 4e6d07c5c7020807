"""energy_sim: electrical energy of industrial robot cells, simulated in MuJoCo.

Stages (``../shared/DESIGN.md``): scenario → models (MJCF) → program (Ruckig,
override β) → dynamics (MuJoCo split inverse dynamics) → drive chain (grid
power) → cell (timing, β_opt, strategies O1-O6) → reports. Importing the
package does no work and does not import rerun, matplotlib or dm_control.
"""

from energy_sim.axis_closed_form import coefficients, move_energy, round_trip_energy
from energy_sim.axis_study import AxisStudy, TestT1Config, TestTConfig, run_axis_study
from energy_sim.cartesian_axis import AxisMotionLimits, AxisParams, CartesianAxis, MoveResult
from energy_sim.cell import Cell, CellRobot, PeriodRun
from energy_sim.cell_study import CellStudy, RobotStudy, run_cell_study
from energy_sim.cell_timing import STRATEGIES, CellTiming, RobotTiming, find_beta_opt
from energy_sim.drive import (
    DriveChain,
    DriveParams,
    EnergyLedger,
    PowerTrace,
    brake_schedule,
    energy_ledger,
    simulate_drive,
    write_trace_csv,
)
from energy_sim.dynamics import FrictionParams, InverseDynamics, SplitTorques, motor_loads
from energy_sim.exceptions import (
    DataError,
    DriveError,
    EnergySimError,
    ModelError,
    OutputError,
    ParameterError,
    ScenarioError,
    TrajectoryError,
)
from energy_sim.paths import mjcf_dir, mjcf_path
from energy_sim.process_states import read_state_log, timings_from_signals, write_state_log
from energy_sim.profiles import ProfileSamples, PtpProfile, RuckigProfile
from energy_sim.program import ProgramPlan, ProgramSamples, ProgramSpec, plan
from energy_sim.robot import (
    KR210_BALANCER,
    KR210_LIMITS,
    BalancerParams,
    PayloadParams,
    balancer_torque,
    build_kr210_model,
)
from energy_sim.robot_program import BrakeSettings, RobotModel, RobotRun, RobotSpec
from energy_sim.scenario import Scenario, load_scenario
from energy_sim.trajectory import AxisLimits, PtpMove, check_override, plan_ptp

__version__ = "0.1.0"

__all__ = (
    "KR210_BALANCER",
    "KR210_LIMITS",
    "STRATEGIES",
    "AxisLimits",
    "AxisMotionLimits",
    "AxisParams",
    "AxisStudy",
    "BalancerParams",
    "BrakeSettings",
    "CartesianAxis",
    "Cell",
    "CellRobot",
    "CellStudy",
    "CellTiming",
    "DataError",
    "DriveChain",
    "DriveError",
    "DriveParams",
    "EnergyLedger",
    "EnergySimError",
    "FrictionParams",
    "InverseDynamics",
    "ModelError",
    "MoveResult",
    "OutputError",
    "ParameterError",
    "PayloadParams",
    "PeriodRun",
    "PowerTrace",
    "ProfileSamples",
    "ProgramPlan",
    "ProgramSamples",
    "ProgramSpec",
    "PtpMove",
    "PtpProfile",
    "RobotModel",
    "RobotRun",
    "RobotSpec",
    "RobotStudy",
    "RobotTiming",
    "RuckigProfile",
    "Scenario",
    "ScenarioError",
    "SplitTorques",
    "TestT1Config",
    "TestTConfig",
    "TrajectoryError",
    "__version__",
    "balancer_torque",
    "brake_schedule",
    "build_kr210_model",
    "check_override",
    "coefficients",
    "energy_ledger",
    "find_beta_opt",
    "load_scenario",
    "mjcf_dir",
    "mjcf_path",
    "motor_loads",
    "move_energy",
    "plan",
    "plan_ptp",
    "read_state_log",
    "round_trip_energy",
    "run_axis_study",
    "run_cell_study",
    "simulate_drive",
    "timings_from_signals",
    "write_state_log",
    "write_trace_csv",
)
