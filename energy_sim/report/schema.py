"""The result types: what ``results.json`` holds for each scenario kind, as typed dicts.

Each kind's report module builds its results as a plain dict
(``results_dict`` in :mod:`energy_sim.report.axis`, :mod:`~energy_sim.report.robot`,
:mod:`~energy_sim.report.cell`, :mod:`~energy_sim.report.calibration`; a sweep's
``summary.json``: :func:`energy_sim.report.sweep.summary_dict`). The
:class:`~typing.TypedDict` classes below describe those dicts key by key, units in
each key's description; :func:`results_schema` turns them into the JSON Schema
published as ``docs/results_schema.json`` (``scripts/update_results_schema.py``
writes it; ``tests/test_docs_site.py`` checks that the file is up to date and
that every bundled scenario's output validates against it). docs/results.md
describes the files in words.

The schema is strict where the structure is fixed: a dict with fixed keys has
``additionalProperties: false`` and every key it always writes is required,
so a missing or renamed key fails validation. Dicts keyed by a name the
scenario chooses (robots, calibrated keys, collected values) admit any key;
dicts keyed by a strategy (O1-O7), a brake delay of Table II ("20", "5",
"0.1" [s]) or an axis (A1-A6) admit only those. Keys a kind writes only in
some runs (``dynamics: forward``, a planned strategy O7, a takt) are optional.

Nothing of the package imports this module: it is for the schema script, the
tests and the docs (pydantic builds the schema; the run writes plain dicts).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, TypeAdapter, with_config
from pydantic.json_schema import GenerateJsonSchema
from typing_extensions import NotRequired, TypedDict

#: The JSON Schema dialect of the published schema.
DIALECT = "https://json-schema.org/draft/2020-12/schema"

#: A dict with fixed keys: unknown keys are an error; key docstrings are descriptions.
_FIXED = ConfigDict(extra="forbid", use_attribute_docstrings=True)

#: Meike's strategies O1-O6 and the planned O7 (docs/planner.md).
Strategy = Literal["O1", "O2", "O3", "O4", "O5", "O6", "O7"]
#: The strategies compared with the reference O1.
Saving = Literal["O2", "O3", "O4", "O5", "O6", "O7"]
#: The brake delays T_b of Meike's Table II [s], as results.json writes them.
BrakeDelay = Literal["20", "5", "0.1"]


# --- shared parts -----------------------------------------------------------------------


@with_config(_FIXED)
class PerAxis(TypedDict):
    """One number per axis of the KR 210 (KUKA's names A1-A6), in the unit of the key."""

    A1: float
    A2: float
    A3: float
    A4: float
    A5: float
    A6: float


@with_config(_FIXED)
class Servo(TypedDict):
    """The servo of a forward run (docs/forward.md)."""

    bandwidth_hz: float
    """Servo bandwidth f_c [Hz]."""
    damping_ratio: float
    """Servo damping ratio ζ [-]."""


@with_config(_FIXED)
class Tracking(TypedDict):
    """How well the servos followed the reference in a forward run (docs/forward.md)."""

    timestep_s: float
    """MuJoCo physics step h [s]."""
    servo: Servo
    """The servo's bandwidth and damping."""
    loop: Literal["coupled", "recorded", "chunked"]
    """``coupled``: the drive chain stepped with the physics; ``recorded``: steps recorded,
    then the whole-trace drive."""
    max_error_rad: PerAxis
    """Largest joint position error |q − q_ref| per axis [rad]."""
    rms_error_rad: PerAxis
    """RMS joint position error per axis over the run [rad]."""
    saturation_s: PerAxis
    """Time each motor ran at its peak torque [s]."""
    torque_deviation_pct: PerAxis
    """Torque deviation Δτ of Meike (11), forward against inverse mode, per axis [%]."""
    E_forward_J: float
    """Grid energy of the forward run [J]."""
    E_inverse_J: float
    """Grid energy of the same program by inverse dynamics [J]."""
    energy_deviation_pct: float
    """100·(E_forward − E_inverse)/E_inverse [%]."""


@with_config(_FIXED)
class Gap(TypedDict):
    """An energy computed two ways: by the β identity and by a re-simulation."""

    identity_kJ: float
    """Energy from the time-scaling identity (no new simulation) [kJ]."""
    resimulated_kJ: float
    """The same energy re-simulated (Ruckig at the override, MuJoCo, the drive chain) [kJ]."""
    rel_gap: float
    """|identity − resimulated|/resimulated [-]."""


@with_config(_FIXED)
class PlannedMove(TypedDict):
    """One move of a strategy-O7 plan."""

    name: str
    """The move's name in the program."""
    fixed: bool
    """Marked ``fixed: true``: the move keeps its timing."""
    free: bool
    """The planner chose the move's override."""
    beta: float
    """The move's override ratio β [-] (1: as programmed)."""
    duration_ref_s: float
    """Duration at β = 1 [s]."""
    duration_s: float
    """Duration in the plan [s]."""
    E_ref_kJ: float
    """Grid energy of the move at β = 1 [kJ]."""
    E_kJ: float
    """Grid energy of the move in the plan [kJ]."""
    torque_share: float
    """Largest motor torque over the move as a share of the motor peak torque [-]."""
    speed_share: float
    """Largest motor speed over the move as a share of the motor's maximum speed [-]."""


@with_config(_FIXED)
class PlannedWait(TypedDict):
    """One wait (standstill) of a strategy-O7 plan and its brakes."""

    name: str
    """The wait's name."""
    duration_s: float
    """Duration of the wait [s]."""
    brakes: Literal["open", "closed"]
    """Whether the brakes close during the wait."""
    T_b_s: float | None
    """Brake delay after which they close [s]; null when they stay open."""
    E_kJ: float
    """Grid energy of the wait [kJ]."""


@with_config(_FIXED)
class Plan(TypedDict):
    """Strategy O7 of one robot: the whole program planned (docs/planner.md)."""

    E_kJ: float
    """Grid energy over the cycle with the plan [kJ]."""
    saving_vs_O1_pct: float
    """Saving against the reference O1, 100·(E_O1 − E_O7)/E_O1 [%]."""
    saving_vs_O6_pct: float
    """Saving against Meike's best strategy O6 [%]."""
    program_s: float
    """Duration of the program in the plan [s]."""
    wait_at_home_s: float
    """Wait at home until the cycle ends [s]."""
    feasible: bool
    """Every sample of the plan within the motor limits (peak torque, maximum speed), and
    the reference within the motor and rectifier limits."""
    brake_cycles_per_cycle: int
    """Brake closings per production cycle."""
    evaluations: int
    """Energy evaluations the planner spent."""
    source: str
    """``planner``, or the name of the seed that was best."""
    moves: list[PlannedMove]
    """The moves, in program order."""
    waits: list[PlannedWait]
    """The waits, in program order."""
    verification: NotRequired[Gap]
    """The plan's energy re-simulated (when the study verifies it)."""


# --- kind: cartesian_axis ---------------------------------------------------------------


@with_config(_FIXED)
class AxisOptimumT(TypedDict):
    """An optimum of Test T: the total time T and its energy."""

    T_s: float
    """Total time T of the move [s]."""
    E_J: float
    """Energy per round trip [J]."""


@with_config(_FIXED)
class AxisCompareT(TypedDict):
    """The energy at the paper's comparison point of Test T, and the reduction there."""

    T_s: float
    """Total time T of the comparison point [s]."""
    E_J: float
    """Simulated energy per round trip there [J]."""
    E_closed_form_J: float | None
    """Closed-form energy there [J]; null for a profile without one (Ruckig)."""
    reduction_pct: float
    """Simulated reduction at the optimum against the comparison point [%]."""
    reduction_closed_form_pct: float | None
    """The same reduction by the closed form [%]; null without one."""


@with_config(_FIXED)
class AxisCurveT(TypedDict):
    """The energy curve of Test T over the searched range."""

    T_s: list[float]
    """Total times T [s]."""
    E_J: list[float | None]
    """Simulated energy per round trip [J]; null where undefined."""
    E_closed_form_J: list[float | None] | None
    """Closed-form energy [J]; null for a profile without a closed form."""


@with_config(_FIXED)
class AxisTestT(TypedDict):
    """Test T of one profile (Carabin Sec. 4): the time T that minimises the energy."""

    T_s: float
    """The energy-optimal total time T, from simulation [s]."""
    E_J: float
    """Energy per round trip at the optimum [J]."""
    at_range_edge: bool
    """The optimum lies at an end of the searched range."""
    closed_form: AxisOptimumT | None
    """The optimum of the closed forms (7)/(8); null for a profile without one."""
    compare: AxisCompareT
    """The comparison point of the paper and the reduction."""
    curve: AxisCurveT
    """E(T) over the range."""


@with_config(_FIXED)
class AxisOptimumT1(TypedDict):
    """An optimum of Test t1: the ratio t1/T and its energy."""

    t1_over_T: float
    """Acceleration time over total time, t1/T [-]."""
    E_J: float
    """Energy per round trip [J]."""


@with_config(_FIXED)
class AxisCompareT1(TypedDict):
    """The energy at the paper's comparison point of Test t1, and the reduction there."""

    t1_over_T: float
    """t1/T of the comparison point [-]."""
    E_J: float
    """Simulated energy per round trip there [J]."""
    E_closed_form_J: float | None
    """Closed-form energy there [J]; null for a profile without one."""
    reduction_pct: float
    """Simulated reduction at the optimum against the comparison point [%]."""
    reduction_closed_form_pct: float | None
    """The same reduction by the closed form [%]; null without one."""


@with_config(_FIXED)
class AxisCurveT1(TypedDict):
    """The energy curve of Test t1 over the searched range."""

    t1_over_T: list[float]
    """Ratios t1/T [-]."""
    E_J: list[float | None]
    """Simulated energy per round trip [J]; null where undefined."""
    E_closed_form_J: list[float | None] | None
    """Closed-form energy [J]; null for a profile without a closed form."""


@with_config(_FIXED)
class AxisTestT1(TypedDict):
    """Test t1 of one profile (Carabin Sec. 4): the ratio t1/T that minimises the energy."""

    t1_over_T: float
    """The energy-optimal t1/T at the fixed T, from simulation [-]."""
    E_J: float
    """Energy per round trip at the optimum [J]."""
    at_range_edge: bool
    """The optimum lies at an end of the searched range."""
    closed_form: AxisOptimumT1 | None
    """The optimum of the closed forms; null for a profile without one."""
    compare: AxisCompareT1
    """The comparison point of the paper and the reduction."""
    curve: AxisCurveT1
    """E(t1/T) over the range."""


@with_config(_FIXED)
class AxisResults(TypedDict):
    """``results.json`` of ``kind: cartesian_axis`` (Carabin & Scalera 2020)."""

    scenario: str
    """The scenario's name."""
    kind: Literal["cartesian_axis"]
    """The scenario kind."""
    energy_per: str
    """What one energy covers: a round trip (out and back)."""
    accounting: str
    """How the power is counted: signed e·i (Carabin (4)) or max(e·i, 0) (Carabin (11))."""
    L_m: float
    """Stroke L of the move [m]."""
    dt_s: float
    """Simulation step [s]."""
    test_T: dict[str, AxisTestT]
    """Test T per motion profile (``trapezoidal``, ``cycloidal``, ``ruckig``)."""
    test_t1: dict[str, AxisTestT1]
    """Test t1 per motion profile."""
    ruckig_T_O_s: float | None
    """Duration of the jerk-limited Ruckig move at override 1 [s]; null without Ruckig."""


# --- kind: robot_program ----------------------------------------------------------------


@with_config(_FIXED)
class ProgramTimings(TypedDict):
    """The program's timings from its plan [s]."""

    t_c: float
    """Cycle time t_c: program start to arrival at home [s]."""
    t_h: float
    """Duration of the move home t_h (after the last standstill) [s]."""
    t_o: float
    """The rest of the program, t_c − t_h [s]."""
    standstills: list[float]
    """Duration of each standstill [s]."""


@with_config(_FIXED)
class SignalTimings(TypedDict):
    """The same timings read from the APPL_RUN, IN_HOME and STOPPED signals [s]."""

    t_c: float
    """Cycle time t_c [s]."""
    t_h: float
    """Duration of the move home t_h [s]."""
    standstills: list[float]
    """Duration of each standstill [s]."""


@with_config(_FIXED)
class EnergyLedgerJ(TypedDict):
    """Energy drawn from the grid over the run and where it goes [J]."""

    E_ac_J: float
    """Energy drawn from the grid E_ac [J]."""
    E_mech_net_J: float
    """Net mechanical energy at the motor shafts [J]."""
    E_Cu_J: float
    """Motor copper losses [J]."""
    E_Fe_J: float
    """Motor iron losses [J]."""
    E_add_J: float
    """Motor additional losses [J]."""
    E_inv_loss_J: float
    """Inverter losses [J]."""
    E_rec_loss_J: float
    """Rectifier losses [J]."""
    E_D_J: float
    """Energy burnt in the brake chopper [J]."""
    E_br_J: float
    """Energy of the holding brakes' coils [J]."""
    E_cab_J: float
    """Energy of the control cabinet [J]."""
    dW_C_J: float
    """Change of the DC-bus capacitor's energy [J]."""


@with_config(_FIXED)
class ProgramFiles(TypedDict):
    """The files written beside results.json (names relative to the run folder)."""

    trace: str
    """The power trace, ``trace.parquet`` or ``trace.csv``."""
    states: str
    """The process-state log, ``states.csv``."""
    segments: str
    """The planned segments, ``segments.csv``."""


@with_config(_FIXED)
class Takt(TypedDict):
    """A robot program planned into its takt (``cycle_time_s``)."""

    cycle_time_s: float
    """The takt: program and wait at home [s]."""
    usage: float
    """Usage t_c/takt [-]."""
    E_kJ: dict[Strategy, float]
    """Grid energy per cycle of each strategy [kJ]."""
    saving_pct: dict[Saving, float]
    """Saving of each strategy against O1 [%] (> 0: saved)."""
    plan: Plan
    """Strategy O7: the program planned."""


@with_config(_FIXED)
class RobotProgramResults(TypedDict):
    """``results.json`` of ``kind: robot_program``: one robot's program, energies in J."""

    scenario: str
    """The scenario's name."""
    kind: Literal["robot_program"]
    """The scenario kind."""
    timings_s: ProgramTimings
    """Timings from the plan [s]."""
    timings_from_signals_s: SignalTimings
    """Timings from the process-state signals [s]."""
    home_override: float
    """Override ratio β of the move home [-]."""
    energy_J: EnergyLedgerJ
    """The energy ledger [J]."""
    ledger_residual_J: float
    """E_ac minus the sum of the ledger's terms [J] (≈ 0)."""
    mean_P_ac_W: float
    """Mean grid power over the run [W]."""
    brake_closings: int
    """Times the brakes closed in the run."""
    peak_motor_torque_Nm: PerAxis
    """Largest |motor torque| per axis [N·m]."""
    motor_peak_torque_limit_Nm: PerAxis
    """Each motor's peak torque [N·m]."""
    feasible: bool
    """Every sample within the motor limits (peak torque, maximum speed; in the forward
    mode the time at the peak torque) and the rectifier's rating (peak and RMS current)."""
    motor_limit_excess: str | None
    """The worst excess of those limits in words; null when feasible."""
    files: ProgramFiles
    """The run's other files."""
    dynamics: NotRequired[Literal["forward"]]
    """Only with ``dynamics: forward`` (inverse-mode files do not have the key)."""
    tracking: NotRequired[Tracking]
    """Only with ``dynamics: forward``: the servos' tracking."""
    takt: NotRequired[Takt]
    """Only with ``cycle_time_s``: the program planned into its takt."""


# --- kind: welding_cell -----------------------------------------------------------------


@with_config(_FIXED)
class StrategyInfo(TypedDict):
    """What one strategy sets (Meike IV-B; O7 the planner's)."""

    beta: float | Literal["beta_opt", "per move"]
    """Override of the move home: 1.0, ``beta_opt`` (the energy-optimal β) or
    ``per move`` (O7) [-]."""
    T_b_s: float
    """Brake delay T_b at home [s]."""
    description: str
    """The strategy in words."""


@with_config(_FIXED)
class Signature(TypedDict):
    """The energy signature E(β) of one robot at one brake delay (Meike Fig. 7 d-f)."""

    beta: list[float]
    """Override ratios β of the move home [-]."""
    E_kJ: list[float]
    """Grid energy over the cycle at each β [kJ]."""


@with_config(_FIXED)
class Verification(TypedDict):
    """The β identity checked against a re-simulation at one strategy's β and T_b."""

    strategy: Strategy
    """The strategy checked."""
    beta: float
    """Its override of the move home [-]."""
    T_b_s: float
    """Its brake delay [s]."""
    identity_kJ: float
    """Energy by the time-scaling identity [kJ]."""
    resimulated_kJ: float
    """The same energy re-simulated [kJ]."""
    rel_gap: float
    """|identity − resimulated|/resimulated [-]."""


@with_config(_FIXED)
class CellRobotResults(TypedDict):
    """One robot of the cell: Table II (timing, β) and Table III (energies) of Meike."""

    usage: float
    """Usage t_c/t_gc [-]."""
    beta_min: float
    """Smallest override of the move home that keeps the cycle, β_min [-]."""
    t_c_s: float
    """Cycle time t_c of the robot's program [s]."""
    t_h_s: float
    """Duration of the move home t_h [s]."""
    t_ah_s: float
    """Time at home until the cycle ends, t_ah [s]."""
    beta_opt: dict[BrakeDelay, float]
    """Energy-optimal override β_opt per brake delay T_b ("20", "5", "0.1" [s]) [-]."""
    E_ref_kJ: float
    """Grid energy over the cycle with O1 (the reference) [kJ]."""
    E_kJ: dict[Strategy, float]
    """Grid energy over the cycle per strategy [kJ]."""
    feasible: dict[Strategy, bool]
    """Per strategy: every sample within the motor limits, and the O1 cycle's rectifier
    current within its rating."""
    reference_excess: str | None
    """The reference's worst excess of the motor or rectifier limits in words
    (``allow_infeasible: true``); null when feasible."""
    saving_pct: dict[Saving, float]
    """Saving against O1 per strategy [%] (> 0: saved)."""
    change_pct: dict[Saving, float]
    """Change against O1 per strategy [%] (Table III: < 0 saved)."""
    brake_cycles_per_cycle: dict[Strategy, int]
    """Brake closings per production cycle, per strategy."""
    brake_cycles_per_year: dict[Strategy, float]
    """Brake closings per year of production, per strategy [1/a]."""
    brake_limit_exceeded: dict[Strategy, bool]
    """Per strategy: the brake closings exceed the warranty limit per year."""
    signature: dict[BrakeDelay, Signature]
    """The energy signature E(β) per brake delay."""
    verification: NotRequired[Verification]
    """The β identity against a re-simulation (when the study verifies it)."""
    plan: NotRequired[Plan]
    """Strategy O7 (with a ``planner``)."""


@with_config(_FIXED)
class CellTotals(TypedDict):
    """The cell: the sum over its robots."""

    E_ref_kJ: float
    """Grid energy of the cell over the cycle with O1 [kJ]."""
    E_kJ: dict[Strategy, float]
    """Grid energy of the cell over the cycle per strategy [kJ]."""
    saving_pct: dict[Saving, float]
    """Saving against O1 per strategy [%] (> 0: saved)."""
    change_pct: dict[Saving, float]
    """Change against O1 per strategy [%] (Table III: < 0 saved)."""


@with_config(_FIXED)
class PlanClearance(TypedDict):
    """The robots' clearance along the O7 plans' timelines."""

    clearance_m: float
    """The clearance required between the robots [m]."""
    kept: bool
    """The clearance was kept along every move of the plans."""
    distance_m: NotRequired[float]
    """The closest approach [m] (when one was found)."""
    t_s: NotRequired[float]
    """Time in the cycle of the closest approach [s]."""
    robots: NotRequired[list[str]]
    """The two robots."""
    steps: NotRequired[list[str]]
    """The step each robot was in."""
    geoms: NotRequired[list[str]]
    """The two MuJoCo geoms."""


@with_config(_FIXED)
class ForwardRobot(TypedDict):
    """One robot's period of one strategy simulated forward."""

    feasible: bool
    """Within the motor and rectifier limits in the inverse mode, and no servo at its
    motor's peak torque longer than 0.02 s in the forward run."""
    beta: float
    """Override of the move home [-]."""
    T_b_s: float
    """Brake delay [s]."""
    E_kJ: float
    """Grid energy of the forward run over the cycle [kJ]."""
    E_inverse_kJ: float
    """The same by inverse dynamics [kJ]."""
    energy_deviation_pct: float
    """100·(forward − inverse)/inverse [%]."""
    tracking: Tracking
    """The servos' tracking."""


@with_config(_FIXED)
class ForwardCell(TypedDict):
    """The cell's forward energy of one strategy against the inverse mode."""

    E_kJ: float
    """Grid energy of the cell, forward [kJ]."""
    E_inverse_kJ: float
    """The same by inverse dynamics [kJ]."""
    energy_deviation_pct: float
    """100·(forward − inverse)/inverse [%]."""


@with_config(_FIXED)
class ForwardStrategy(TypedDict):
    """One strategy run forward: per robot and for the cell."""

    robots: dict[str, ForwardRobot]
    """Per robot, by name."""
    cell: ForwardCell
    """The cell."""


@with_config(_FIXED)
class WeldingCellResults(TypedDict):
    """``results.json`` of ``kind: welding_cell`` (Meike et al. 2014): β as fractions,
    energies in kJ over the cycle t_gc + t_t, savings in %."""

    scenario: str
    """The scenario's name."""
    kind: Literal["welding_cell"]
    """The scenario kind."""
    t_gc_s: float
    """Global cycle time t_gc [s]."""
    t_t_s: float
    """Transfer time t_t [s]."""
    strategies: dict[Strategy, StrategyInfo]
    """What each strategy sets."""
    robots: dict[str, CellRobotResults]
    """Per robot, by name."""
    cell: CellTotals
    """The whole cell."""
    plan_clearance: NotRequired[PlanClearance]
    """With a ``planner`` and a clearance check: the clearance along the O7 plans."""
    dynamics: NotRequired[Literal["forward"]]
    """Only with ``dynamics: forward``."""
    forward: NotRequired[dict[Strategy, ForwardStrategy]]
    """Only with ``dynamics: forward``: the strategies simulated forward."""


# --- kind: calibration ------------------------------------------------------------------


@with_config(_FIXED)
class FittedValue(TypedDict):
    """One calibrated value (docs/calibration.md), in the unit of its key."""

    initial: float
    """The start value."""
    value: float
    """The fitted value."""
    std: float | None
    """Its standard error; null at a bound or when not identifiable."""
    min: float
    """Lower bound of the search."""
    max: float
    """Upper bound of the search."""
    at_bound: bool
    """The fitted value lies at a bound."""
    identifiable: bool
    """False: the data do not pin the value down (see ``note``)."""
    correlated_with: list[str]
    """Keys whose correlation with this one exceeds the limit."""
    note: str
    """Why the value is not identifiable ("" if it is)."""


@with_config(_FIXED)
class BeforeAfter(TypedDict):
    """A number before and after the fit (null where it does not apply)."""

    before: float | None
    """Before the fit."""
    after: float | None
    """After the fit."""


@with_config(_FIXED)
class TargetFit(TypedDict):
    """One target number and the model's value before and after the fit."""

    quantity: Literal["E_ref_kJ", "E_kJ", "change_pct", "beta_opt", "E_ac_kJ", "mean_P_W"]
    """The quantity (its unit is in its name; ``beta_opt`` [-])."""
    robot: str | None
    """The robot; null: the whole cell (or the one robot of a program)."""
    strategy: str | None
    """The strategy of ``E_kJ`` and ``change_pct``."""
    T_b_s: float | None
    """The brake delay of ``beta_opt`` [s]."""
    value: float
    """The target value."""
    weight: float
    """The residual's weight [-]."""
    sigma: float
    """The target's uncertainty, in the quantity's unit."""
    model_before: float
    """The model's value before the fit."""
    model_after: float
    """The model's value after the fit."""


@with_config(_FIXED)
class TimeShift(TypedDict):
    """The fitted time shift of a power log [s]."""

    value: float
    """The shift [s]."""
    std: float | None
    """Its standard error [s]."""
    min: float
    """Lower bound [s]."""
    max: float
    """Upper bound [s]."""
    at_bound: bool
    """The shift lies at a bound."""


@with_config(_FIXED)
class LogFit(TypedDict):
    """One measured power log and how well the model matches it."""

    power_csv: str
    """The log's file, as the scenario names it."""
    robot: str | None
    """The robot the meter measured (welding cell)."""
    strategy: str | None
    """The strategy the cell ran (welding cell)."""
    beta: BeforeAfter
    """The override of the move home the model ran, before and after [-]."""
    windows: int
    """Number of averaging windows compared."""
    window_s: float
    """Width of a window [s]."""
    sigma_W: float
    """Uncertainty of one window mean [W]."""
    E_measured_kJ: float
    """The log's energy over the windows [kJ]."""
    rms_W: BeforeAfter
    """RMS of (model − measured) window means [W]."""
    energy_error_pct: BeforeAfter
    """The model's energy error against the log [%]."""
    samples: Literal["mean", "instant"]
    """What one sample of the log holds."""
    time_shift_s: TimeShift | None
    """The fitted shift of the log; null when not fitted."""


@with_config(_FIXED)
class Correlation(TypedDict):
    """The correlation matrix of the fitted values (and the logs' time shifts)."""

    keys: list[str]
    """The row and column names: the keys, then the logs' time shifts."""
    matrix: list[list[float | None]]
    """Correlation coefficients [-]; null where not computed."""


@with_config(_FIXED)
class CalibrationFiles(TypedDict):
    """The files written beside results.json."""

    calibrated: str
    """The base scenario with the fitted values, ``calibrated.yaml``."""
    report: str
    """The report, ``report.txt``."""
    power_figure: NotRequired[str]
    """With power logs: ``power.png``."""
    targets_figure: NotRequired[str]
    """With targets: ``targets.png``."""


@with_config(_FIXED)
class CalibrationResults(TypedDict):
    """``results.json`` of ``kind: calibration`` (docs/calibration.md)."""

    scenario: str
    """The scenario's name."""
    kind: Literal["calibration"]
    """The scenario kind."""
    base_scenario: str
    """Path of the base scenario file."""
    base_kind: Literal["robot_program", "welding_cell"]
    """The base scenario's kind."""
    method: str
    """The fitting method (``least_squares``, ``cma``)."""
    success: bool
    """The fit converged (false: the budget ran out, the best point is kept)."""
    message: str
    """The optimiser's message."""
    parameters: dict[str, FittedValue]
    """Per calibrated key."""
    rms_W: BeforeAfter
    """RMS window residual over all logs [W]; null without logs."""
    energy_error_pct: BeforeAfter
    """Energy error over all logs [%]; null without logs."""
    targets: list[TargetFit]
    """The targets, in the scenario's order."""
    logs: list[LogFit]
    """The power logs, in the scenario's order."""
    cost: BeforeAfter
    """The cost ½Σr² [-]."""
    s2: float
    """Residual variance factor of the covariance [-]."""
    correlation: Correlation
    """The correlation matrix."""
    evaluations: int
    """Residual evaluations of the fit and its Jacobian."""
    model_evaluations: int
    """Simulations of the base scenario."""
    files: CalibrationFiles
    """The run's other files."""


# --- kind: sweep (summary.json) ---------------------------------------------------------


@with_config(_FIXED)
class SweepColumns(TypedDict):
    """The columns of results.parquet beside the index and status columns."""

    parameters: list[str]
    """The varied keys."""
    collected: list[str]
    """The collected result paths."""


@with_config(_FIXED)
class SweepError(TypedDict):
    """One of the most frequent errors of the failed variants."""

    error: str
    """The error message."""
    variants: int
    """Variants that failed with it."""


@with_config(_FIXED)
class ParameterSpan(TypedDict):
    """The values a parameter took over the variants, in the unit of its key."""

    min: float | None
    """Smallest value."""
    max: float | None
    """Largest value."""
    mean: float | None
    """Mean value."""


@with_config(_FIXED)
class CollectedStats(TypedDict):
    """Statistics of one collected value over the variants that finished, in its unit."""

    n: int
    """Variants with a finite value."""
    base: float | None
    """The value of the base scenario."""
    mean: float | None
    """Mean over the variants."""
    std: float | None
    """Standard deviation (n − 1); null for fewer than 2 variants."""
    min: float | None
    """Smallest value."""
    max: float | None
    """Largest value."""
    quantiles: dict[str, float | None]
    """Quantiles by percentage ("5", "50", "95" and those the scenario asks for) [%] →
    value."""


@with_config(_FIXED)
class Sensitivity(TypedDict):
    """One parameter's rank correlation with a collected value."""

    parameter: str
    """The parameter's key."""
    spearman: float | None
    """Spearman's ρ [-]; null when either is constant or too few variants."""


@with_config(_FIXED)
class SweepSummary(TypedDict):
    """``summary.json`` of ``kind: sweep`` (a sweep writes no results.json; docs/sweeps.md)."""

    scenario: str
    """The scenario's name."""
    kind: Literal["sweep"]
    """The scenario kind."""
    base_scenario: str
    """Path of the base scenario file."""
    base_kind: str
    """The base scenario's kind."""
    design: Literal["grid", "random", "sobol"]
    """The design of the variants."""
    samples: int | None
    """Variants drawn (random, sobol); null for a grid."""
    seed: int | None
    """Seed of the design; null for a grid."""
    backend: str
    """Where the variants ran, in words."""
    wall_s: float
    """Wall time of the sweep [s]."""
    resumed: int
    """Variants taken from an interrupted run."""
    columns: SweepColumns
    """The parameter and collected columns of results.parquet."""
    variants: int
    """Number of variants."""
    ok: int
    """Variants that finished."""
    failed: int
    """Variants that failed."""
    errors: list[SweepError]
    """The most frequent errors (at most 10)."""
    parameters: dict[str, ParameterSpan]
    """Per varied key."""
    collected: dict[str, CollectedStats]
    """Per collected result path."""
    sensitivity: dict[str, list[Sensitivity]]
    """Per collected value, the parameters by |ρ|, largest first."""


#: Every kind's results (a sweep's summary), told apart by ``kind``.
Results = Annotated[
    AxisResults | RobotProgramResults | WeldingCellResults | CalibrationResults | SweepSummary,
    Field(discriminator="kind"),
]


class _Generate(GenerateJsonSchema):
    """pydantic's generator without the titles it derives from key names ("T S")."""

    def field_title_should_be_set(self, schema: Any) -> bool:
        return False


def results_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of every kind's results.json and a sweep's
    summary.json, as published in ``docs/results_schema.json``."""
    adapter = TypeAdapter(Results)
    body = _plain(adapter.json_schema(schema_generator=_Generate, ref_template="#/$defs/{model}"))
    # pydantic writes the union as oneOf with an OpenAPI discriminator, which JSON Schema
    # validators do not read: they report "not valid under any of the given schemas". One
    # if/then per kind gives a validator the branch, so errors name the key that is wrong.
    mapping = body.pop("discriminator")["mapping"]
    del body["oneOf"]
    dispatch = {
        "type": "object",
        "required": ["scenario", "kind"],
        "properties": {"kind": {"enum": sorted(mapping)}},
        "allOf": [
            {"if": {"properties": {"kind": {"const": k}}}, "then": {"$ref": ref}}
            for k, ref in sorted(mapping.items())
        ],
    }
    return {
        "$schema": DIALECT,
        "title": "energy_sim results",
        "description": (
            "results.json of a run of kind cartesian_axis, robot_program, welding_cell or "
            "calibration, or summary.json of a run of kind sweep (told apart by 'kind'). "
            "Generated from energy_sim.report.schema by scripts/update_results_schema.py; "
            "the keys and their units: docs/results.md."
        ),
        **dispatch,
        **body,
    }


def _plain(node: Any) -> Any:
    """The schema with each description on one line, in Markdown's backticks (the docstrings
    are reStructuredText: ````code````)."""
    if isinstance(node, dict):
        return {
            k: " ".join(v.replace("``", "`").split())
            if k == "description" and isinstance(v, str)
            else _plain(v)
            for k, v in node.items()
        }
    if isinstance(node, list):
        return [_plain(v) for v in node]
    return node
