"""``energy_sim/WeldingCell-v0``: the Meike welding cell as a Gymnasium environment.

One step is one production cycle of the cell: the agent sets each robot's
override ratio β of the move home (and, optionally, its brake release delay
T_b); the cell's energy over the cycle is the cell study's
(:meth:`energy_sim.cell.period.CellRobot.energy`, Meike (2), (42)-(50)).
With ``dynamics="forward"`` MuJoCo runs the cycle instead: all robots in one
composed model under servo control, the drive chain coupled every physics
step (:class:`energy_sim.cell.forward.CellForward`). Design notes: docs/envs.md.
"""

from __future__ import annotations

import dataclasses
import math
import os
from operator import attrgetter
from typing import Any, Literal, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from energy_sim.cell.cycle import TIMING_COLUMNS, CellCycles, longest_period_s
from energy_sim.cell.forward import ForwardCycles
from energy_sim.cell.period import REFERENCE_BETA, REFERENCE_T_B_S, Cell
from energy_sim.cell.study import CellSetup
from energy_sim.cell.table import CellTables, DrawnTable, DrawnTables, period_table
from energy_sim.cell.variability import ProductionVariability
from energy_sim.checks import check_interval, check_number
from energy_sim.drive.brakes import T_MIN_S
from energy_sim.drive.ledger import EnergyLedger
from energy_sim.envs.scenarios import setup_of
from energy_sim.envs.spaces import ActionMap, exact_parts
from energy_sim.exceptions import ParameterError
from energy_sim.robot.feasibility import FORWARD_SATURATION_TOL_S
from energy_sim.scenario import Scenario, build_cell

#: Observation columns, one row per robot (units in the names; energies in kJ).
OBS_COLUMNS = (*TIMING_COLUMNS, "E_last_kJ")
#: Per-robot reward parts: the phases of one period (:class:`energy_sim.cell.period.PeriodParts`).
ROBOT_PARTS = ("program", "move_home", "hold", "brakes_closed")
DEFAULT_SCENARIO = "welding_cell.yaml"
#: Meike's shorter brake delay of O2/O5 [s], the default fixed T_b.
DEFAULT_BRAKE_DELAY_S = 5.0
#: β of the action's ends: 0.02 (the lowest point of the cell study's signatures) to 1.
BETA_RANGE = (0.02, 1.0)
#: T_b of the action's ends [s]: the controller minimum (Meike IV-B) to 30 s (longer than
#: any wait at home of the bundled cell, 28.7 s: the brakes never close).
BRAKE_DELAY_RANGE_S = (T_MIN_S, 30.0)
#: With dynamics="forward", a β this close below β_min (relative) is β_min, not raised.
BETA_MIN_RTOL = 1e-9
_LEDGER_FIELDS = tuple(f.name for f in dataclasses.fields(EnergyLedger))
_ledger_values = attrgetter(*_LEDGER_FIELDS)


def _ledger_rows(ledgers) -> np.ndarray:
    """(fields, n) [J]: the robots' :class:`EnergyLedger` values, one row per field."""
    return np.array([_ledger_values(lg) for lg in ledgers]).T.copy()


DYNAMICS = ("inverse", "forward")
#: What the action sets: the move home's β per robot (Meike), or every free move's.
ACTIONS = ("beta_home", "per_move")
#: How a cycle is evaluated: each period exactly (one compiled call per robot), or looked
#: up in the robots' period tables (:mod:`energy_sim.cell.table`; the batched env's way).
EVALUATIONS = ("exact", "table")


class CycleTiming(NamedTuple):
    """The timing of one stepped cycle, per robot (n,) and of the cycle."""

    period_s: np.ndarray
    brake_cycles: np.ndarray  #: int64
    late: np.ndarray  #: bool
    cycle_time_s: float
    nominal_s: float
    excess_s: float

    @classmethod
    def of(cls, cycle) -> CycleTiming:
        """From a :class:`~energy_sim.cell.cycle.Cycle` (the exact evaluation)."""
        runs = cycle.periods
        return cls(
            np.array([r.period_s for r in runs]),
            np.array([r.brake_cycles for r in runs]),
            cycle.late,
            cycle.cycle_time_s,
            cycle.nominal_s,
            cycle.excess_s,
        )


class MoveLayout(NamedTuple):
    """Where one robot's per-move action elements go (``action="per_move"``)."""

    n_moves: int  #: the robot's moves (one time scale each)
    free: tuple[int, ...]  #: the moves the action scales (not ``fixed``, of non-zero length)
    move_names: tuple[str, ...]  #: of the free moves
    wait_names: tuple[str, ...]  #: the wait standstills, then "home"


class CellDraw(NamedTuple):
    """What one cell timing sets in a :class:`WeldingCellEnv` (its ``draw_state``)."""

    supply_ok: np.ndarray  #: (n,) each robot's O1 cycle within the rectifier rating
    beta_lo: np.ndarray  #: (n,) the action's β lower ends (β_min on time, clipped)
    timing_obs: np.ndarray  #: (n, 6) the timing columns of the observation
    tables: list[DrawnTable] | None  #: evaluation="table" with variability: per robot


def move_layouts(cell: Cell) -> tuple[MoveLayout, ...]:
    """Each robot's :class:`MoveLayout`, from its reference program's segments."""
    out = []
    for robot in cell.robots:
        model = robot.timed(cell.timing)
        moves = [seg for seg in model.segments if seg.kind == "move"]
        free = tuple(i for i, seg in enumerate(moves) if not seg.fixed and seg.duration_s > 0)
        waits = [seg.name for seg in model.segments if seg.kind == "wait"]
        names = _unique([moves[i].name for i in free])
        out.append(MoveLayout(len(moves), free, names, _unique([*waits, "home"])))
    return tuple(out)


def _unique(names: list[str]) -> tuple[str, ...]:
    """``names`` with a repeated one numbered (``name #2``, ...): one name per element."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} #{seen[name]}")
    return tuple(out)


def cell_setup(scenario: str | os.PathLike | Scenario | CellSetup | Cell | None) -> CellSetup:
    """The :class:`CellSetup` of ``scenario`` (None: the bundled welding cell; a file is
    built once per process and content, :func:`~energy_sim.envs.scenarios.setup_of`)."""
    accepted = {CellSetup: lambda s: s, Cell: CellSetup}
    return setup_of(scenario, "welding_cell", DEFAULT_SCENARIO, build_cell, accepted)


def _check_table(evaluation, dynamics, action, brake_delay) -> str:
    """``evaluation``, checked against the options a period table can serve."""
    if not isinstance(evaluation, str) or evaluation not in EVALUATIONS:
        raise ParameterError(f"evaluation = {evaluation!r}: must be 'exact' or 'table'")
    if evaluation == "table":
        refusals = (
            (dynamics != "inverse", f"dynamics = {dynamics!r}", "dynamics='inverse'"),
            (action != "beta_home", f"action = {action!r}", "action='beta_home'"),
            (brake_delay == "action", "brake_delay = 'action'", "a fixed brake_delay in s"),
        )
        for refused, what, needs in refusals:
            if refused:
                raise ParameterError(
                    f"evaluation = 'table' with {what}: a period table holds one robot's "
                    f"periods over its move home's β at one brake delay; it needs {needs} "
                    "(or use evaluation='exact')"
                )
    return evaluation


def _modes(dynamics, action, setup: CellSetup) -> tuple[str, str]:
    """The env's dynamics (default: the scenario's) and action mode, checked together."""
    if dynamics is None:
        dynamics = "inverse" if setup.forward is None else "forward"
    if not isinstance(dynamics, str) or dynamics not in DYNAMICS:
        raise ParameterError(f"dynamics = {dynamics!r}: must be 'inverse' or 'forward'")
    if not isinstance(action, str) or action not in ACTIONS:
        raise ParameterError(f"action = {action!r}: must be 'beta_home' or 'per_move'")
    if action == "per_move" and dynamics == "forward":
        raise ParameterError(
            "action = 'per_move': runs in the inverse mode only (a forward cycle needs "
            "every robot on time, which a per-move action cannot be held to); use "
            "dynamics='inverse'"
        )
    return dynamics, action


class WeldingCellEnv(gym.Env[np.ndarray, np.ndarray]):
    """Choose each robot's override ratio β (and brake delay T_b) for the next production cycle.

    ## Description

    The four-robot body-shop cell of Meike et al. (2014), Sec. IV, built from a
    ``welding_cell`` scenario. Each robot runs its program, whose last move —
    home — runs at override ratio β (t_s = t_h/β, Meike (47)); it then waits at
    home with the brakes open for T_b and closed for the rest of the cycle
    (Meike (49)-(50)). A slower move home draws less dynamic power but holds
    the arm longer; closing the brakes early saves the holding power. One step
    is one cycle, evaluated as the cell study does (the periodic steady state
    of the cycle's timing), so the reward equals the cell study's energy for
    the same β and T_b.

    ## Action Space

    ``Box(-1, 1, (n,), float32)`` with n robots (scenario order), mapped
    affinely onto each robot's on-time range β ∈ [max(β_min,k, lo), hi] of the
    coming cycle's timing (Meike (45), (47)-(50); ``beta_range`` = [lo, hi],
    default [0.02, 1]): β = lo_k + (a + 1)/2 · (hi − lo_k), so that no action
    makes a cycle late (the leading robot's β is 1). With ``allow_late=True``
    every robot's β spans the whole ``beta_range``, and a late cycle costs
    ``late_penalty_kJ_per_s`` per second (default: the cell's mean power,
    :meth:`mean_power_kW`). With ``brake_delay="action"`` the Box is ``(2n,)``: β of every
    robot, then T_b [s] of every robot, mapped onto ``brake_delay_range_s``
    (default [0.1, 30] s; the brake rule raises T_b below the controller's
    0.1 s to 0.1 s). With ``allow_late=True``, β below a robot's β_min costs
    what the model says: the robot arrives late and waits only t_t (Meike
    (50)), and the cycle is late (see Rewards). ``invalid_action="clip"`` (default) puts ±inf
    and values outside [-1, 1] on the nearest bound and NaN on +1 (full speed,
    brakes held longest), and flags it in ``info["action_clipped"]``;
    ``"raise"`` rejects them with ``ParameterError``. :meth:`action_for` gives
    the action of physical values; ``info["beta"]``, ``info["T_b_s"]`` the
    values applied. With ``dynamics="forward"`` the cell is simulated on one
    common grid of the nominal cycle, so no robot can be late: a β below its
    β_min is raised to β_min and flagged in ``info["beta_raised"]`` (every
    action of the Box stays valid, also with ``invalid_action="raise"``).

    With ``action="per_move"`` the Box holds one element per free move of every
    robot (not ``fixed``, of non-zero length; robots in scenario order, moves in
    program order): that move's time scale (Meike (37) per move, the cell
    study's strategy O7); fixed moves keep scale 1. On time (the default), the
    element is the move's share u = (a + 1)/2 of its robot's slack t_gc − t_c:
    move i takes D_i + slack·u_i/max(1, Σu) (its scale D_i/(that), within
    ``beta_range``), so that the program always ends by t_gc; with
    ``allow_late=True`` the element is the scale itself on ``beta_range``.
    With ``brake_delay="action"`` one element per wait standstill and
    the wait at home of every robot follows, mapped onto
    ``brake_delay_range_s`` (a delay longer than the standstill: the brakes stay
    open); with a fixed ``brake_delay`` the wait standstills stay open and home
    closes after it. :attr:`action_names` names every element;
    :attr:`layouts` gives each robot's free moves. A program that ends after
    t_gc is late (only with ``allow_late=True``). ``info`` adds ``scales`` and
    ``delays_s`` (per robot:
    one scale per move, one delay per wait and home); ``info["beta"]`` is the
    move home's scale. Inverse mode only.

    ## Observation Space

    ``Box(0, high, (n, 7), float32)``, one row per robot, columns
    :data:`OBS_COLUMNS`: program duration t_c [s], move home t_h [s] (β = 1),
    available time t_ah = t_gc − t_c + t_h [s] (Meike (44)), usage t_c/t_gc,
    β_min = t_h/t_ah (45), transfer time t_t [s], and the robot's energy in
    the last cycle [kJ] (0 after a reset). The timing is that of the coming
    cycle (it changes only with ``variability``). ``high`` is finite: the
    largest timing the variability allows, and for the energy twice that of
    the longest cycle in the action range (energies are clipped to it).

    ## Rewards

    Minus the cell's energy drawn from the grid over the cycle, in kJ:
    −Σ_k E_k/1000 (Meike (42)). ``info["reward_parts_kJ"]`` splits it per
    robot into the phases of :data:`ROBOT_PARTS` — the unchanged program, the
    move home, waiting with the brakes open, waiting with them closed — each
    an array (n,), plus ``"late_penalty"`` (a float): −``late_penalty_kJ_per_s``
    × the cycle's lateness [s] (0 by default). The parts are multiples of
    2⁻³⁶ kJ, so that they sum to the reward exactly in any order; the reward
    equals the cell study's energy to ~1e-13 relative. A cycle is late when a
    robot's β < β_min: ``info["cycle_time_s"]`` (the longest robot period)
    exceeds ``info["nominal_cycle_time_s"]`` = t_gc + t_t and
    ``info["cycle_time_violation"]`` is True. As in the cell study, only the
    late robot's own longer period is charged, not the other robots' longer
    wait. ``info`` also carries each robot's ``energy_kJ``, ``ledger_J`` (the
    energy ledger by destination, J, one array (n,) per field), ``period_s``,
    ``late``, ``brake_cycles``, ``feasible`` (every sample of the robot's period
    within the motor limits: the reference program, and each scale the action set
    down to where the move still keeps them), and ``cell_energy_kJ``, ``t_gc_s``,
    ``t_t_s``.

    With ``dynamics="forward"`` the energies are those of the cycle simulated
    forward (the forward trace's grid power split at the same phase
    boundaries: the reward equals minus the forward cell energy to ~1e-13),
    and ``info`` adds ``dynamics`` ("forward"), ``E_inverse_kJ`` (n,) (the
    same cycle in the inverse mode, what the default environment returns),
    ``beta_raised`` (n,), ``max_error_rad``, ``rms_error_rad`` and
    ``saturation_s`` (n, 6) (the tracking report of each robot,
    :class:`~energy_sim.robot.tracking.TrackingReport`).

    ## Starting State

    The scenario's nominal timing, or with ``variability`` a timing drawn
    from ``np_random`` (seeded by ``reset(seed=...)``); last energies 0.

    ## Episode End

    Truncation after ``max_episode_steps`` cycles (600 by registration: one
    8 h shift). Termination only with ``terminate_on_violation=True``, on a
    late cycle.

    ## Arguments

    * ``scenario``: path of a ``welding_cell`` scenario (default the bundled
      ``scenarios/welding_cell.yaml``), a loaded ``Scenario``, a ``CellSetup``
      or a ``Cell``.
    * ``brake_delay``: T_b [s] of every robot (default 5 s, Meike O2/O5; ``inf``:
      the brakes never close) or ``"action"``.
    * ``beta_range``, ``brake_delay_range_s``: the action's physical ranges.
    * ``terminate_on_violation``: end the episode on a late cycle.
    * ``allow_late``: let β go below β_min (and per-move scales past the slack):
      a late cycle is then possible and penalised (default False: on time).
    * ``late_penalty_kJ_per_s``: reward penalty per second of lateness (default:
      the cell's mean power with ``allow_late``, else 0).
    * ``variability``: :class:`~energy_sim.cell.variability.ProductionVariability`
      or a mapping of its fields (random standstill durations and transfer
      time, per episode or per cycle); ``True``: ±10 % on each process
      standstill and t_t ∈ [5, 7] s per episode; off by default.
    * ``invalid_action``: ``"clip"`` or ``"raise"`` (Action Space).
    * ``dynamics``: ``"inverse"`` (the loads of the reference trajectory, the
      cell study's fast evaluation, ~3000 steps/s) or ``"forward"`` (MuJoCo
      steps the cell under servo control with the scenario's ``servo``,
      ``forward_loop`` and ``dt_s``; about one step per 1-2 s of wall time on
      the bundled cell); default: the scenario's ``dynamics`` key (inverse for
      a ``Cell`` or ``CellSetup`` without forward settings).
    * ``action``: ``"beta_home"`` (default: the move home's β per robot, Meike)
      or ``"per_move"`` (every free move's time scale; Action Space).
    * ``evaluation``: ``"exact"`` (default: each period one compiled call) or
      ``"table"`` (each robot's periods looked up in a table over β,
      :mod:`energy_sim.cell.table`: the energies within ~1e-7 of the exact ones
      (~4e-7 with ``variability``, each drawn timing a correction of the
      scenario's tables), their split by phase and destination within ~2e-5 of a
      robot's energy (up to ~7e-5 with wide variability), the timing exact; the
      batched env's evaluation, docs/envs.md). ``"table"`` needs the inverse
      dynamics, ``action="beta_home"`` and a fixed ``brake_delay``.
    * ``render_mode``: None only (nothing to render).

    ## Version History

    * v0: initial version; the ``dynamics`` and ``action`` arguments added
      later; then the on-time default action range (each robot's β from its
      β_min; ``allow_late=True`` gives the earlier [0.02, 1] for every robot,
      with the cell's mean power as the default late penalty); then ``evaluation``
      and the vector entry point (``gymnasium.make_vec``, docs/envs.md); then
      ``evaluation="table"`` with ``variability``.
    """

    metadata = {"render_modes": []}  # noqa: RUF012  (Gymnasium's class attribute)

    def __init__(
        self,
        scenario: str | os.PathLike | Scenario | CellSetup | Cell | None = None,
        *,
        brake_delay: float | Literal["action"] = DEFAULT_BRAKE_DELAY_S,
        beta_range: tuple[float, float] = BETA_RANGE,
        brake_delay_range_s: tuple[float, float] = BRAKE_DELAY_RANGE_S,
        terminate_on_violation: bool = False,
        late_penalty_kJ_per_s: float | None = None,
        allow_late: bool = False,
        variability: ProductionVariability | dict | bool | None = None,
        invalid_action: Literal["clip", "raise"] = "clip",
        dynamics: Literal["inverse", "forward"] | None = None,
        action: Literal["beta_home", "per_move"] = "beta_home",
        evaluation: Literal["exact", "table"] = "exact",
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ParameterError(
                f"render_mode = {render_mode!r}: WeldingCell-v0 renders nothing; use None"
            )
        self.render_mode = None
        self._check_options(
            brake_delay, beta_range, brake_delay_range_s, terminate_on_violation, allow_late
        )
        if late_penalty_kJ_per_s is not None:
            late_penalty_kJ_per_s = check_number(
                "late_penalty_kJ_per_s", late_penalty_kJ_per_s, 0.0, "kJ/s"
            )
        self.variability = ProductionVariability.from_value(variability)
        setup = cell_setup(scenario)
        self.dynamics, self.action = _modes(dynamics, action, setup)
        self.evaluation = _check_table(evaluation, self.dynamics, self.action, brake_delay)
        # evaluation="table": built on the first reset (DrawnTables with variability)
        self._tables: CellTables | DrawnTables | None = None
        self._setup = setup
        self._forward: ForwardCycles | None = None  # the current cell's, built on first use
        self.base_cell = setup.cell
        robots = self.base_cell.robots
        n = len(robots)
        self.n_robots = n
        self.robot_names = tuple(r.name for r in robots)
        self.layouts = move_layouts(self.base_cell) if self.action == "per_move" else None
        self._actions = self._action_map(invalid_action)
        self.action_space = self._actions.space
        self._T_b = None if self.brake_action else np.full(n, float(self.brake_delay))
        if late_penalty_kJ_per_s is None:  # allow_late: a late second costs the cell's mean power
            late_penalty_kJ_per_s = self.mean_power_kW() if allow_late else 0.0
        self.late_penalty_kJ_per_s = float(late_penalty_kJ_per_s)
        self._obs_high = self._observation_high(self.beta_range[0], self.brake_delay_range_s[1])
        self.observation_space = spaces.Box(
            np.zeros((n, len(OBS_COLUMNS)), dtype=np.float32), self._obs_high, dtype=np.float32
        )
        # within the motor limits: the reference, and each scale down to its floor (the
        # variability changes standstills and t_t only: the moves, and these, stay)
        self._reference_ok = np.array([r.reference_excess() is None for r in robots])
        if self.layouts is None:  # (n,): each robot's move home
            self._scale_lo = np.array([r.feasible_beta_lo() for r in robots])
        else:  # per robot (M,): each move
            self._scale_lo = [r.feasible_scale_lo() for r in robots]
        self._cell: Cell | None = None
        self._cycles: CellCycles | None = None
        self._timing_obs = np.zeros((n, len(OBS_COLUMNS) - 1))
        self._obs = np.zeros((n, len(OBS_COLUMNS)))
        self._last_kJ = np.zeros(n)

    def _check_options(
        self, brake_delay, beta_range, brake_delay_range_s, terminate_on_violation, allow_late
    ) -> None:
        """The constructor's numeric and flag options, checked and kept."""
        beta_lo, beta_hi = check_interval("beta_range", beta_range, 0.0, 1.0)
        if beta_lo <= 0.0:
            raise ParameterError(f"beta_range = {list(beta_range)!r}: the low end must be > 0")
        T_lo, T_hi = check_interval("brake_delay_range_s", brake_delay_range_s, 0.0, 3600.0, "s")
        self.beta_range, self.brake_delay_range_s = (beta_lo, beta_hi), (T_lo, T_hi)
        self.brake_action = brake_delay == "action"
        if not self.brake_action:
            if isinstance(brake_delay, str):
                raise ParameterError(
                    f"brake_delay = {brake_delay!r}: must be a delay in s or 'action'"
                )
            if brake_delay != math.inf:  # inf: the brakes never close
                brake_delay = check_number("brake_delay", brake_delay, 0.0, "s")
        self.brake_delay = brake_delay
        for name, value in (
            ("terminate_on_violation", terminate_on_violation),
            ("allow_late", allow_late),
        ):
            if not isinstance(value, bool):
                raise ParameterError(f"{name} = {value!r}: must be True or False")
        self.terminate_on_violation, self.allow_late = terminate_on_violation, allow_late

    def _action_map(self, invalid_action: str) -> ActionMap:
        """The action vector: per robot its move home's β (or per free move its share of the
        robot's slack, on time), then the brake delays if they are actions."""
        (beta_lo, beta_hi), (T_lo, T_hi) = self.beta_range, self.brake_delay_range_s
        if self.layouts is None:
            names = [f"beta[{r}]" for r in self.robot_names]
            T_names = [f"T_b_s[{r}]" for r in self.robot_names]
        else:
            pairs = list(zip(self.robot_names, self.layouts, strict=True))
            names = [f"beta[{r}/{m}]" for r, L in pairs for m in L.move_names]
            T_names = [f"T_b_s[{r}/{w}]" for r, L in pairs for w in L.wait_names]
        self._n_beta = len(names)
        lo, hi = [beta_lo] * len(names), [beta_hi] * len(names)
        if self.brake_action:
            names += T_names
            lo, hi = lo + [T_lo] * len(T_names), hi + [T_hi] * len(T_names)
        if self.layouts is not None and not self.allow_late:
            # on time: each free move's element is its share u in [0, 1] of the robot's
            # slack (the shares of a robot summing to more than 1 are scaled down)
            lo[: self._n_beta] = [0.0] * self._n_beta
            hi[: self._n_beta] = [1.0] * self._n_beta
        return ActionMap(lo, hi, names, invalid_action)

    # --- public helpers ---------------------------------------------------------------

    @property
    def cell(self) -> Cell:
        """The cell of the coming cycle (its timing drawn by the variability)."""
        if self._cell is None:
            raise gym.error.ResetNeeded("call reset() first")
        return self._cell

    def mean_power_kW(self) -> float:
        """The cell's mean grid power over its reference cycle (O1: β = 1, T_b = 20 s)
        [kW = kJ/s]: the default ``late_penalty_kJ_per_s`` with ``allow_late=True`` (a
        second of lateness costs a second of the whole cell's production)."""
        tm = self.base_cell.timing
        E = sum(r.energy_J(REFERENCE_BETA, REFERENCE_T_B_S, tm) for r in self.base_cell.robots)
        return E / (tm.t_gc_s + tm.t_t_s) / 1000.0

    @property
    def table_error_rel(self) -> float | None:
        """With ``evaluation="table"``: the tables' estimated largest relative error of a
        period's energy (:class:`~energy_sim.cell.table.PeriodTable`), after the first
        reset; else None."""
        if self._tables is None:
            return None
        return float(np.max(self._tables.error_rel))

    @property
    def action_names(self) -> tuple[str, ...]:
        """What each element of the action sets, in order (e.g. ``beta[R1]``, or with
        ``action="per_move"`` ``beta[R1/home -> approach]`` and ``T_b_s[R1/home]``)."""
        return self._actions.names

    def action_for(self, beta, T_b_s=None) -> np.ndarray:
        """The normalised action (float64) that applies ``beta`` (n,) and, with
        ``brake_delay="action"``, ``T_b_s`` (n,) [s]; decoding it gives them to rounding.

        With ``action="per_move"``: ``beta`` holds, per robot, the overrides of its free
        moves (:attr:`layouts`), or one number for all; ``T_b_s`` per robot the delays of
        its wait standstills, then home, or one number for all.
        """
        if self.layouts is not None:
            return self._per_move_action(beta, T_b_s)
        b = np.broadcast_to(np.asarray(beta, dtype=float), (self.n_robots,))
        lo = self._actions.lo[: self.n_robots]
        b = np.where(np.abs(b - lo) <= 1e-12 * np.abs(lo), lo, b)  # β_min to rounding
        if self.brake_action:
            if T_b_s is None:
                raise ParameterError("T_b_s = None: brake_delay='action' needs T_b_s per robot")
            T = np.broadcast_to(np.asarray(T_b_s, dtype=float), (self.n_robots,))
            return self._actions.encode(np.concatenate([b, T]))
        if T_b_s is not None:
            raise ParameterError(
                f"T_b_s = {T_b_s!r}: the brake delay is fixed at {self.brake_delay!r} s"
            )
        return self._actions.encode(b)

    def _per_move_action(self, beta, T_b_s) -> np.ndarray:
        def flat(values, sizes, what) -> list[float]:
            if isinstance(values, int | float | np.number):
                return [float(values)] * sum(sizes)
            if len(values) != self.n_robots:
                raise ParameterError(f"{what}: need one entry per robot ({self.n_robots})")
            out = []
            for name, v, m in zip(self.robot_names, values, sizes, strict=True):
                v = np.broadcast_to(np.asarray(v, dtype=float), (m,)) if np.ndim(v) == 0 else v
                if len(v) != m:
                    raise ParameterError(f"{what}[{name}]: {len(v)} values, the robot has {m}")
                out += [float(x) for x in v]
            return out

        assert self.layouts is not None
        values = flat(beta, [len(L.free) for L in self.layouts], "beta")
        if not self.allow_late:
            if self._cell is None:
                raise gym.error.ResetNeeded("call reset() first (the slack is the cell's)")
            out, i = [], 0
            for k, L in enumerate(self.layouts):
                m = len(L.free)
                out += self._on_time_shares(k, np.array(values[i : i + m])).tolist()
                i += m
            values = out
        if self.brake_action:
            if T_b_s is None:
                raise ParameterError("T_b_s = None: brake_delay='action' needs the delays")
            values += flat(T_b_s, [len(L.wait_names) for L in self.layouts], "T_b_s")
        elif T_b_s is not None:
            raise ParameterError(
                f"T_b_s = {T_b_s!r}: the brake delay is fixed at {self.brake_delay!r} s"
            )
        return self._actions.encode(np.array(values))

    def _on_time_scales(self, k: int, u: np.ndarray) -> np.ndarray:
        """Robot k's free moves' scales from their shares ``u`` of its slack: move i takes
        D_i + slack·u_i/max(1, Σu) (never late), its scale within ``beta_range``."""
        D, slack = self._move_s[k], self._slack_s[k]
        extra = slack * u / max(1.0, float(u.sum()))
        lo, hi = self.beta_range
        return np.clip(D / (D + extra), lo, hi)

    def _on_time_shares(self, k: int, beta: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`_on_time_scales`: the shares that give ``beta``."""
        D, slack = self._move_s[k], self._slack_s[k]
        extra = np.maximum(D / np.asarray(beta, dtype=float) - D, 0.0)
        if slack <= 0.0:
            if np.any(extra > 1e-12):
                raise ParameterError(
                    f"beta[{self.robot_names[k]}]: the robot has no slack (it leads the cell); "
                    "its moves stay at 1 (allow_late=True to slow them anyway)"
                )
            return np.zeros_like(extra)
        u = extra / slack
        if float(u.sum()) > 1.0 + 1e-9:
            raise ParameterError(
                f"beta[{self.robot_names[k]}]: the moves take {float(extra.sum()):.6g} s more "
                f"than at full speed, more than the robot's slack {slack:.6g} s: the cycle would "
                "be late (allow_late=True to allow it)"
            )
        return np.minimum(u, 1.0)

    def _plans(self, x: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per robot the scales (one per move) and delays (waits, home) of decoded ``x``."""
        assert self.layouts is not None
        scales, delays = [], []
        i, j = 0, self._n_beta
        for k, L in enumerate(self.layouts):
            s = np.ones(L.n_moves)
            s[list(L.free)] = x[i : i + len(L.free)]
            if not self.allow_late:  # shares of the slack → scales (on time)
                s[list(L.free)] = self._on_time_scales(k, x[i : i + len(L.free)])
            i += len(L.free)
            if self.brake_action:
                d = x[j : j + len(L.wait_names)].copy()
                j += len(L.wait_names)
            else:  # the waits open, as in Meike's strategies; home at the fixed delay
                d = np.full(len(L.wait_names), math.inf)
                d[-1] = self.brake_delay
            scales.append(s)
            delays.append(d)
        return scales, delays

    def applied_values(self, action) -> np.ndarray:
        """The physical values :meth:`step` applies for ``action``: β (n,), then T_b [s]
        (n,) with ``brake_delay="action"`` (invalid elements handled as in step)."""
        return self._actions.decode(action)[0]

    # --- Gymnasium API ----------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ParameterError(f"options = {options!r}: WeldingCell-v0 takes no reset options")
        if self._cell is None or self.variability.enabled:
            self._set_cell(self.variability.draw_cell(self.base_cell, self.np_random))
        self._last_kJ = np.zeros(self.n_robots)
        tm = self._cell.timing
        info = {
            "t_gc_s": tm.t_gc_s,
            "t_t_s": tm.t_t_s,
            "nominal_cycle_time_s": tm.t_gc_s + tm.t_t_s,
        }
        return self._observe(), info

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        cell = self.cell
        x, clipped = self._actions.decode(action)
        n = self.n_robots
        if self.layouts is not None:
            return self._step_plans(x, clipped)
        beta = x[:n]
        T_b = x[n:] if self.brake_action else self._T_b.copy()
        forward = self.dynamics == "forward"
        if forward:
            # every β of the action space is valid: below β_min it is raised to β_min, and
            # flagged unless it is β_min to rounding (action_for(β_min) may decode an ulp low)
            beta_min = np.asarray(cell.timing.beta_min, dtype=float)
            raised = beta < beta_min * (1.0 - BETA_MIN_RTOL)
            beta = np.maximum(beta, beta_min)
        if self._tables is not None:
            return self._step_table(beta, T_b, clipped)
        cycle = self._cycles.cycle(beta.tolist(), T_b.tolist())
        runs = cycle.periods
        if forward:  # the forward cycle's phases and ledgers in place of the inverse ones
            fc = self._forward.cycle(beta, T_b, runs)
            flat, ledgers = fc.parts.copy(), list(fc.ledgers)
            extra = {
                "dynamics": "forward",
                "E_inverse_kJ": fc.E_inverse_J / 1000.0,
                "max_error_rad": fc.max_error_rad.copy(),
                "rms_error_rad": fc.rms_error_rad.copy(),
                "saturation_s": fc.saturation_s.copy(),
                "beta_raised": raised,
            }
        else:
            # (n, 4) J: the phases of every robot
            flat = np.array([p for r in runs for p in r.parts]).reshape(n, len(ROBOT_PARTS))
            ledgers, extra = [r.ledger for r in runs], {}
        extra["feasible"] = self._feasible(beta)
        if forward:  # and the servos never at the peak torque longer than allowed
            extra["feasible"] &= fc.saturation_s.max(axis=1) <= FORWARD_SATURATION_TOL_S
        return self._finish(
            CycleTiming.of(cycle), flat, _ledger_rows(ledgers), beta, T_b, clipped, extra
        )

    def _step_table(self, beta: np.ndarray, T_b: np.ndarray, clipped: bool):
        """step() of ``evaluation="table"``: the cycle from the robots' period tables."""
        c = self._tables.evaluate(beta[None])
        late = c.late[0]
        timing = CycleTiming(
            c.period_s[0],
            c.brake_cycles[0],
            late,
            float(c.cycle_time_s[0]),
            self._nominal_s,
            float(c.excess_s[0]),
        )
        values = c.values[0]
        flat, ledger = values[:, : len(ROBOT_PARTS)], values[:, len(ROBOT_PARTS) :].T.copy()
        extra = {"feasible": self._feasible(beta)}
        return self._finish(timing, flat, ledger, beta, T_b, clipped, extra)

    def _feasible(self, beta: np.ndarray) -> np.ndarray:
        """(n,) each robot's period within the motor and supply limits at its move home's
        β: the reference, the supply of this timing, β down to the move's floor."""
        return self._reference_ok & self._supply_ok & (beta >= self._scale_lo - 1e-12)

    def _step_plans(self, x: np.ndarray, clipped: bool):
        """step() of ``action="per_move"``: every robot's period at its plan."""
        scales, delays = self._plans(x)
        cycle = self._cycles.plan_cycle(scales, delays)
        runs = cycle.periods
        n = self.n_robots
        flat = np.array([p for r in runs for p in r.parts]).reshape(n, len(ROBOT_PARTS))
        beta = np.array([r.beta for r in runs])
        T_b = np.array([r.T_b_s for r in runs])
        extra = {
            "scales": tuple(scales),
            "delays_s": tuple(delays),
            "feasible": self._reference_ok
            & self._supply_ok
            & np.array(
                [
                    bool(np.all(s >= lo - 1e-12))
                    for s, lo in zip(scales, self._scale_lo, strict=True)
                ]
            ),
        }
        ledger = _ledger_rows(r.ledger for r in runs)
        return self._finish(CycleTiming.of(cycle), flat, ledger, beta, T_b, clipped, extra)

    def _finish(self, cycle: CycleTiming, flat, ledger, beta, T_b, clipped, extra):
        """The observation, reward and info of a step from its cycle's phases (n, 4) [J] and
        ledger (fields, n) [J]."""
        cell = self.cell
        parts = exact_parts(flat / -1000.0)
        penalty = 0.0  # on time (or no penalty): exactly 0, never -0.0
        if cycle.excess_s != 0.0 and self.late_penalty_kJ_per_s != 0.0:
            penalty = float(exact_parts(-self.late_penalty_kJ_per_s * cycle.excess_s)) + 0.0
        energy = -parts.sum(axis=1)  # exact (multiples of 2^-36)
        reward = float(parts.sum() + penalty)
        violation = bool(cycle.late.any())
        info = {
            "beta": beta.copy(),
            "T_b_s": T_b.copy(),
            "action_clipped": clipped,
            "reward_parts_kJ": {
                **dict(zip(ROBOT_PARTS, parts.T.copy(), strict=True)),
                "late_penalty": penalty,
            },
            "energy_kJ": energy,
            "cell_energy_kJ": float(energy.sum()),
            "ledger_J": dict(zip(_LEDGER_FIELDS, ledger, strict=True)),
            "period_s": cycle.period_s.copy(),
            "late": cycle.late.copy(),
            "brake_cycles": cycle.brake_cycles.copy(),
            "cycle_time_s": cycle.cycle_time_s,
            "nominal_cycle_time_s": cycle.nominal_s,
            "cycle_time_excess_s": cycle.excess_s,
            "cycle_time_violation": violation,
            "t_gc_s": self._t_gc_s,
            "t_t_s": cell.timing.t_t_s,
            **extra,
        }
        self._last_kJ = energy.copy()
        if self.variability.enabled and self.variability.resample == "cycle":
            self._set_cell(self.variability.draw_cell(self.base_cell, self.np_random))
        terminated = bool(violation and self.terminate_on_violation)
        return self._observe(), reward, terminated, False, info

    # --- internals --------------------------------------------------------------------

    def _set_cell(self, cell: Cell) -> None:
        tm = cell.timing
        self._cell = cell
        self._cycles = CellCycles(cell)
        draw = self.draw_state(cell)
        self._supply_ok = draw.supply_ok
        if not self.allow_late:
            if self.layouts is None:  # each robot's β on its on-time range [β_min, hi]
                self._actions.lo[: self.n_robots] = draw.beta_lo
            else:  # the free moves' durations and each robot's slack in this cell
                self._move_s, self._slack_s = [], []
                for r, L in zip(cell.robots, self.layouts, strict=True):
                    model = r.timed(tm)
                    D = np.array([s.duration_s for s in model.segments if s.kind == "move"])
                    program = float(D.sum()) + sum(
                        s.duration_s for s in model.segments if s.kind != "move"
                    )
                    self._move_s.append(D[list(L.free)])
                    self._slack_s.append(max(tm.t_gc_s - program, 0.0))
        if draw.tables is not None:  # a draw: the scenario's tables, corrected
            if self._tables is None:
                self._tables = DrawnTables(self.base_tables(), 1)
            self._tables.set(0, draw.tables)
        elif self.evaluation == "table":  # one table per robot over its action range
            T_b = float(self.brake_delay)
            self._tables = CellTables(cell, T_b, draw.beta_lo, self.beta_range[1])
        if self._forward is None or cell is not self._forward.cell:
            f = self._setup
            self._forward = ForwardCycles(cell, f.forward, f.dt_s, f.placements)
        self._t_gc_s = tm.t_gc_s
        self._nominal_s = tm.t_gc_s + tm.t_t_s  # the cycle time t_gc + t_t [s]
        self._timing_obs = draw.timing_obs
        self._obs = np.column_stack([self._timing_obs, np.zeros(self.n_robots)])  # (n, 7)

    def draw_state(self, cell: Cell) -> CellDraw:
        """What a cell timing sets in this env (no state changed): the supply check, the
        action's β lower ends, the timing observation and, with ``evaluation="table"``
        and variability, the cell's :class:`~energy_sim.cell.table.DrawnTable` per robot.
        The batched env builds its environments' draws with it."""
        tm = cell.timing
        n = self.n_robots
        # the power supply over each robot's O1 cycle of this timing (the rectifier rating)
        supply_ok = np.array([r.supply_excess(tm) is None for r in cell.robots])
        lo_b, hi_b = self.beta_range
        beta_lo = np.full(n, lo_b)
        if not self.allow_late and self.layouts is None:
            beta_lo = np.minimum(np.maximum(np.asarray(tm.beta_min, dtype=float), lo_b), hi_b)
        tables = None
        if self.evaluation == "table" and self.variability.enabled:
            base = self.base_tables()
            tables = [DrawnTable(base[k], cell, k, float(beta_lo[k]), hi_b) for k in range(n)]
        return CellDraw(supply_ok, beta_lo, CellCycles(cell).timing_table(), tables)

    def base_tables(self):
        """With ``evaluation="table"`` and variability: each robot's table at the
        scenario's timing over the whole action range (built once per process)."""
        T_b, (lo, hi) = float(self.brake_delay), self.beta_range
        return tuple(period_table(self.base_cell, k, T_b, lo, hi) for k in range(self.n_robots))

    def _observe(self) -> np.ndarray:
        self._obs[:, -1] = self._last_kJ
        obs = self._obs.astype(np.float32)  # a new array every call
        return np.minimum(obs, self._obs_high, out=obs)

    def _observation_high(self, beta_lo: float, T_hi: float) -> np.ndarray:
        """Finite upper bounds of the observation (n, 7): the variability's extremes."""
        v, base = self.variability, self.base_cell
        tm = base.timing
        t_c_max, t_c_min, t_t_max = v.timing_extremes(base)
        t_h = np.array([r.t_h_s for r in tm.robots])
        t_gc_max = float(t_c_max.max())
        T_b = T_hi if self.brake_action else float(self.brake_delay)
        # energy: the longest period of each robot (β at the low end), stretched to the
        # longest timing the variability allows, times two
        worst = []
        for k, r in enumerate(base.robots):
            t_c = tm.robots[k].t_c_s
            if self.layouts is None:
                E = r.energy(beta_lo, T_b, tm).E_J / 1000.0
                nominal = longest_period_s(base, k, beta_lo, t_c, tm.t_gc_s, tm.t_t_s)
                longest = longest_period_s(base, k, beta_lo, t_c_max[k], t_gc_max, t_t_max)
            else:  # every free move at the low end
                L = self.layouts[k]
                scales = np.ones(L.n_moves)
                scales[list(L.free)] = beta_lo
                model = r.timed(tm)
                waits = [math.inf] * (len(L.wait_names) - 1)
                plan = model.plan_for(scales, T_b, tm.t_gc_s + tm.t_t_s, tm.t_t_s, waits)
                run = model.evaluate(plan)
                E, nominal = run.E_J / 1000.0, run.period_s
                slow = run.program_s + t_c_max[k] - t_c  # the standstills at their longest
                longest = slow + max(t_gc_max + t_t_max - slow, t_t_max)
            worst.append(2.0 * E * longest / nominal)
        high = np.column_stack(
            [
                t_c_max,
                t_h,
                t_gc_max - t_c_min + t_h,
                np.ones(self.n_robots),
                np.ones(self.n_robots),
                np.full(self.n_robots, max(t_t_max, 1.0)),
                np.full(self.n_robots, max(worst)),
            ]
        )
        return (high * (1.0 + 1e-6) + 1e-6).astype(np.float32)
