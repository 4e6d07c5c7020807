"""Tabulated periods: a robot's period energies over β, looked up for many β at once.

The exact evaluation of one period (:meth:`~energy_sim.cell.period.CellRobot.energy`,
one compiled call) costs 20-90 µs on the bundled cell, most of it the drive chain
over the move home's samples. A learner that evaluates thousands of cycles per
second at one cell timing and one brake delay needs E_k(β) many times over the
same curve: :class:`PeriodTable` evaluates it once on a grid and interpolates.

**The table.** :data:`TABLE_POINTS` knots geometric in β over the robot's action
range [lo, hi] (denser at low β, where E(β) bends most), each an exact period:
its energy by phase (:class:`~energy_sim.cell.period.PeriodParts`, Meike (42))
and by destination (:class:`~energy_sim.drive.ledger.EnergyLedger`, Meike
(12)-(34)), the :data:`COLUMNS`. Between knots every column is interpolated
linearly in 1/β — the move home's duration t_h/β (47), and so its holding
energy, is linear in 1/β — so the parts still sum to the interpolated energy
and the ledger still closes (each is linear in the knots' values, which close).
Where the energy or one of its columns jumps (a brake chopper episode more or
less on the DC bus, the brakes at home closing or not: a finite step at one β)
or the timing switches (the forbidden zone's edge, a brake closing), both sides
are located by bisection to :data:`JUMP_ATOL` in β and become knots, as the
planner does (:mod:`energy_sim.period.planner`): the table is then linear on
each side and exact at the edges.

**The timing is not tabulated.** The period, the late flag and the brake
cycles of a β are computed from the program's segment durations in the period
kernel's own order of operations (:func:`~energy_sim.period.kernel.program_duration`,
:func:`~energy_sim.period.kernel.wait_at_home`, Meike (46)-(50)): they equal the
exact evaluation's to the last bit.

**Its error.** Linear interpolation of a smooth curve errs by h²/8·|E''|; the
table estimates its own error from its knots (the table of every other knot,
evaluated at the knots left out, errs ~4× more than the full table) and keeps
it in :attr:`PeriodTable.error_rel` — an estimate, not a bound (measured up to
2.5× below the error). On the bundled welding cell the largest relative error
of a period's energy against the exact evaluation is 1.4e-8 (T_b = 5 s, on time)
to 6.3e-8 (T_b = 1 s, β from 0.02). The split of the energy by phase and by
destination is coarser: the sample at a phase boundary moves between phases as
β changes (a saw-tooth the total does not see), so a part errs by up to ~2e-5 of
the robot's energy (~1 J of 65 kJ; docs/envs.md).

**Drawn timings.** Production variability re-times the cell per episode or cycle
(:mod:`~energy_sim.cell.variability`); a table per draw would cost ~1 s.
:class:`DrawnTable` keeps the scenario's table and adds a correction — the exact
period at the drawn timing minus the table, at a few knots and at both sides of
every timing switch of either timing — interpolated the same way;
:class:`DrawnTables` evaluates N environments, each at its own draw, at once.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from energy_sim.cache import LRUCache
from energy_sim.cell.cycle import LATE_TOL_S as CYCLE_LATE_TOL_S
from energy_sim.cell.period import Cell, CellRobot, PeriodEnergy
from energy_sim.drive.brakes import brake_closes, effective_brake_delay
from energy_sim.drive.ledger import EnergyLedger
from energy_sim.exceptions import ParameterError
from energy_sim.period.kernel import is_late, wait_at_home
from energy_sim.period.reference import MOVE

#: Knots of a table over the robot's β range (2^12 + 1, geometric: over [0.02, 1] the
#: step is 0.096 % of β, 1.9e-5 at β = 0.02 and 9.5e-4 at β = 1).
TABLE_POINTS = 4097
#: A knot-to-knot change that departs from both neighbours' by more than this times
#: the larger of them (plus :data:`JUMP_REL` of the energy) is a jump, located by
#: bisection (:func:`_jumps`).
JUMP_FACTOR = 2.0
JUMP_REL = 1e-7
#: A jump's edges are located to this [β] (the planner's resolution).
JUMP_ATOL = 1e-9
#: Jumps located per table; beyond them the table interpolates across (stated in
#: :attr:`PeriodTable.unresolved_jumps`).
MAX_JUMPS = 64
_LEDGER_FIELDS = tuple(f.name for f in dataclasses.fields(EnergyLedger))
#: The tabulated columns [J]: the period's phases (PeriodParts order), then its ledger.
COLUMNS = ("program_J", "move_home_J", "hold_J", "brakes_closed_J", *_LEDGER_FIELDS)
N_PARTS = 4
#: Knots of a drawn timing's correction (:class:`DrawnTable`), geometric over its β range;
#: the timing's switches add two each.
CORRECTION_POINTS = 17
#: A drawn timing's DC-bus edge (a kink, not a jump) is located to this [β]: the
#: linear interpolation across it then errs by < 1e-8 of a period's energy.
BUS_ATOL = 1e-7
#: Tables kept per process (one robot, timing, brake delay and range each; a table of
#: 4097 knots is ~0.5 MB).
TABLE_CACHE_SIZE = 64


def _row(p: PeriodEnergy) -> list[float]:
    return [*p.parts, *dataclasses.astuple(p.ledger)]


def _jumps(E: np.ndarray, floor: np.ndarray | float | None = None) -> np.ndarray:
    """The cells of ``E`` (knot j to j + 1) where it jumps: the cell's change departs from
    each neighbour's change by more than :data:`JUMP_FACTOR` times the larger of the
    neighbours' changes (plus ``floor``, default :data:`JUMP_REL` of ``E``). A smooth
    curve changes like its neighbours to O(h²); a kink — even a V — by at most twice its
    neighbours' change; a cell beside a jump changes like its other neighbour: none is
    a jump."""
    d = np.diff(E)
    if len(d) < 2:
        return np.empty(0, dtype=int)
    if floor is None:
        floor = JUMP_REL * np.abs(E[:-1])
    left = np.concatenate([d[1:2], d[:-1]])  # the first and last cells: one neighbour
    right = np.concatenate([d[1:], d[-2:-1]])
    size = JUMP_FACTOR * np.maximum(np.abs(left), np.abs(right)) + floor
    return np.flatnonzero((np.abs(d - left) > size) & (np.abs(d - right) > size))


class PeriodTable:
    """Robot ``k``'s period at brake delay ``T_b_s`` over β ∈ [lo, hi], tabulated.

    :meth:`lookup` gives the :data:`COLUMNS` of many β at once; :meth:`timing`
    their exact period, late flag and brake cycles.
    """

    def __init__(
        self, cell: Cell, k: int, T_b_s: float, lo: float, hi: float, points: int = TABLE_POINTS
    ) -> None:
        if not 0.0 < lo <= hi <= 1.0:
            raise ParameterError(f"beta range [{lo!r}, {hi!r}]: must satisfy 0 < lo <= hi <= 1")
        if isinstance(points, bool) or not isinstance(points, int) or points < 3:
            raise ParameterError(f"table points = {points!r}: must be an integer >= 3")
        robot: CellRobot = cell.robots[k]
        tm = cell.timing
        self.robot, self.cell_timing = robot, tm
        self.T_b_s, self.lo, self.hi = float(T_b_s), float(lo), float(hi)
        top = self._energy(self.hi)
        self.program = ProgramTiming.of(robot, tm, self.T_b_s, top)
        if lo == hi:  # one value of β: one knot
            self.beta = np.array([self.hi])
            self.values = np.array([_row(top)])
            self.error_rel, self.edges, self.unresolved_jumps = 0.0, np.empty(0), 0
            self.switches: tuple[tuple[float, float], ...] = ()
            self.bus_switches: tuple[tuple[float, float], ...] = ()
        else:
            self._build(points, top)
        self._u = 1.0 / self.beta
        self._du = np.diff(self._u)
        self._dy = np.diff(self.values, axis=0)

    # --- building -------------------------------------------------------------------

    def _energy(self, beta: float) -> PeriodEnergy:
        """The exact period at β (one compiled call)."""
        return self.robot.energy(beta, self.T_b_s, self.cell_timing)

    def _build(self, points: int, top: PeriodEnergy) -> None:
        betas = np.geomspace(self.lo, self.hi, points)  # uniform in log β
        betas[0], betas[-1] = self.lo, self.hi
        energies = [self._energy(b) for b in betas[:-1].tolist()] + [top]
        values = np.array([_row(p) for p in energies])
        self.bus_switches = tuple(
            (a, b) for a, b, _, _ in _bus_switches(betas, energies, self._energy, JUMP_ATOL)
        )
        E = values[:, :N_PARTS].sum(axis=1)
        # jumps of the energy, and of any column alone (energy moving between phases or
        # destinations at one β cancels in the sum): the column that jumps most decides
        scale = JUMP_REL * np.abs(E[:-1])
        columns = np.column_stack([E, values])
        steps = np.zeros((len(E) - 1, columns.shape[1]))
        for c in range(columns.shape[1]):
            cells = _jumps(columns[:, c], scale)
            steps[cells, c] = np.abs(np.diff(columns[:, c]))[cells]
        jumps = np.flatnonzero(steps.max(axis=1) > 0.0)
        self.unresolved_jumps = max(0, len(jumps) - MAX_JUMPS)
        xs, ys, edges = [betas], [values], []
        for j in jumps[:MAX_JUMPS].tolist():
            c = int(np.argmax(steps[j]))  # 0: the energy, else column c - 1
            a, b = float(betas[j]), float(betas[j + 1])
            mid = 0.5 * (columns[j, c] + columns[j + 1, c])
            lower = columns[j, c] < mid
            pa = pb = None
            while b - a > JUMP_ATOL:
                x = 0.5 * (a + b)
                p = self._energy(x)
                v = p.E_J if c == 0 else _row(p)[c - 1]
                if (v < mid) == lower:
                    a, pa = x, p
                else:
                    b, pb = x, p
            new = [(x, p) for x, p in ((a, pa), (b, pb)) if p is not None]
            if new:
                xs.append(np.array([x for x, _ in new]))
                ys.append(np.array([_row(p) for _, p in new]))
            edges.append(a)
        switches = self._switches(betas)
        self.switches = tuple((a, b) for _, a, b in switches)
        for _, a, b in switches:  # the timing's own switches, located exactly
            xs.append(np.array([a, b]))
            ys.append(np.array([_row(self._energy(a)), _row(self._energy(b))]))
            edges.append(a)
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
        keep = np.concatenate([[True], np.diff(x) > 0])
        self.beta, self.values, self.edges = x[keep], y[keep], np.array(edges)
        cells = np.array([*jumps.tolist(), *(j for j, _, _ in switches)], dtype=int)
        self.error_rel = self._error_estimate(betas, E, cells)

    def _switches(self, betas: np.ndarray) -> list[tuple[int, float, float]]:
        """The β where the timing switches between knots (:func:`timing_switches`)."""
        return timing_switches(lambda b: _state(self.timing(b)), betas)

    @staticmethod
    def _error_estimate(betas, E, cells) -> float:
        """The uniform grid's interpolation error, estimated: every other knot
        interpolated from its neighbours errs ~4× the full grid's (h² of linear
        interpolation); the ``cells`` with a jump or a switch are left out (their edges
        are knots)."""
        if len(betas) < 3:
            return 0.0
        odd = np.arange(1, len(betas) - 1, 2)
        bad = set(cells.tolist()) | {j + 1 for j in cells.tolist()}
        odd = np.array([i for i in odd.tolist() if i not in bad and i - 1 not in bad], dtype=int)
        if len(odd) == 0:
            return 0.0
        u = 1.0 / betas
        w = (u[odd] - u[odd - 1]) / (u[odd + 1] - u[odd - 1])
        coarse = E[odd - 1] * (1.0 - w) + E[odd + 1] * w
        scale = np.maximum(np.abs(E[odd]), 1e-300)
        return float(np.max(np.abs(coarse - E[odd]) / scale)) / 4.0

    # --- looking up -----------------------------------------------------------------

    def lookup(self, beta: np.ndarray) -> np.ndarray:
        """The :data:`COLUMNS` [J] at each β of ``beta`` (N,): (N, C), linear between knots
        (β outside [lo, hi] is a caller's error: the action map keeps β inside)."""
        if len(self.beta) == 1:
            return np.repeat(self.values, len(beta), axis=0)
        i = np.searchsorted(self.beta, beta, side="right") - 1
        np.clip(i, 0, len(self.beta) - 2, out=i)
        t = (1.0 / beta - self._u[i]) / self._du[i]  # linear in 1/β
        return self.values[i] + t[:, None] * self._dy[i]

    def program_s(self, beta: np.ndarray) -> np.ndarray:
        """The program's duration [s] at each β (:meth:`ProgramTiming.program_s`)."""
        return self.program.program_s(beta)

    def timing(self, beta: np.ndarray) -> Timing:
        """Each β's period [s], forbidden-zone flag and brake cycles (Meike (46)-(50))."""
        return self.program.timing(beta)


class Timing(NamedTuple):
    period_s: np.ndarray  #: (N,) the period [s]
    forbidden: np.ndarray  #: (N,) bool: the program ends after t_gc (Meike (48))
    brake_cycles: np.ndarray  #: (N,) int64


class ProgramTiming(NamedTuple):
    """A robot's period timing at one cell timing and brake delay, on arrays of β.

    The program's segment durations at β = 1 (``duration_s`` (..., S): one row, or
    one per environment when cells of different timings are stacked), which of
    them the move home's β scales, the cycle window t_gc + t_t and t_t [s], the
    effective brake delay at home and the brake cycles of the waits (their delays
    are fixed). :meth:`timing` follows the period kernel's order of operations
    (:func:`~energy_sim.period.kernel.program_duration`, ``wait_at_home``,
    ``is_late``, ``brake_closes``), so its numbers are the kernel's bit for bit.
    """

    duration_s: np.ndarray  #: (..., S) each segment at β = 1 [s]
    scaled: tuple[bool, ...]  #: (S,) the segment is a move the home β scales
    window_s: np.ndarray | float  #: t_gc + t_t [s]
    t_t_s: np.ndarray | float  #: the least wait at home [s]
    T_close_s: float  #: the brakes at home close this long after the arrival [s]
    wait_cycles: np.ndarray | int  #: brake cycles of the wait standstills

    @classmethod
    def of(cls, robot: CellRobot, tm, T_b_s: float, top: PeriodEnergy) -> ProgramTiming:
        """Robot ``robot``'s timing in the cell timing ``tm``; ``top`` its exact period
        at any β (gives the waits' brake cycles: the period's minus home's)."""
        ref = robot.timed(tm).reference
        # the moves the plan scales by β: the move home's (Meike's t_h)
        by_beta = robot.home_plan(0.5, T_b_s, tm).scales != 1.0
        scaled = tuple(
            bool(ref.kind[s] == MOVE and by_beta[ref.scale[s]]) for s in range(ref.kind.shape[0])
        )
        T_close = effective_brake_delay(T_b_s)
        wait_home = top.period_s - top.t_prog_end_s
        wait_cycles = top.brake_cycles - int(brake_closes(T_close, wait_home))
        window = tm.t_gc_s + tm.t_t_s
        return cls(
            np.array(ref.duration, dtype=float), scaled, window, tm.t_t_s, T_close, wait_cycles
        )

    def program_s(self, beta: np.ndarray) -> np.ndarray:
        """The program's duration [s] at each β: Σ D/β over the move home + the rest, in
        the order of :func:`~energy_sim.period.kernel.program_duration` (bit for bit)."""
        total = np.zeros(len(beta))
        for s, scaled in enumerate(self.scaled):
            D = self.duration_s[..., s]
            total = total + (D / beta if scaled else D / 1.0)
        return total

    def timing(self, beta: np.ndarray) -> Timing:
        """Each β's period [s], forbidden-zone flag and brake cycles (Meike (46)-(50)), by
        the period kernel's own rules on arrays."""
        program = self.program_s(beta)
        wait = wait_at_home(program, self.window_s, self.t_t_s)
        forbidden = is_late(program, self.window_s, self.t_t_s)
        cycles = self.wait_cycles + brake_closes(self.T_close_s, wait).astype(np.int64)
        return Timing(program + wait, forbidden, cycles)


def _state(tm: Timing) -> np.ndarray:
    """(N, 2) what the timing switches on: the forbidden zone and the brake cycles."""
    return np.stack([tm.forbidden.astype(np.int64), tm.brake_cycles], axis=1)


def timing_switches(state, betas: np.ndarray) -> list[tuple[int, float, float]]:
    """The β where ``state`` (β (N,) to (N, m) integers, cheap: no energy evaluated)
    changes between the knots ``betas`` — the program ends after t_gc (Meike (48):
    the wait at home becomes t_t) or the brakes at home close — each as a pair
    a < b within :data:`JUMP_ATOL` on its two sides, by bisection; with the cell j
    of ``betas`` it lies in."""
    s = state(betas)
    out = []
    for j in np.flatnonzero(np.any(s[1:] != s[:-1], axis=1)).tolist():
        a, b = float(betas[j]), float(betas[j + 1])
        sa = s[j]
        while b - a > JUMP_ATOL:
            x = 0.5 * (a + b)
            if np.array_equal(state(np.atleast_1d(x))[0], sa):
                a = x
            else:
                b = x
        out.append((j, a, b))
    return out


#: (the cell, its table) per key: the cell kept, so that a dead cell's id, come back,
#: cannot find another cell's table
_TABLES: LRUCache[tuple, tuple[Cell, PeriodTable]] = LRUCache(TABLE_CACHE_SIZE)


def period_table(
    cell: Cell, k: int, T_b_s: float, lo: float, hi: float, points: int = TABLE_POINTS
) -> PeriodTable:
    """Robot k's :class:`PeriodTable`, built once per process (keyed by the cell object,
    which the environments share per scenario content, and the table's settings)."""
    key = (id(cell), k, float(T_b_s), float(lo), float(hi), int(points))
    entry = _TABLES.get(key)
    if entry is None or entry[0] is not cell:
        entry = _TABLES.put(key, (cell, PeriodTable(cell, k, T_b_s, lo, hi, points)))
    return entry[1]


class CellTables:
    """The cell's tabulated cycles at one brake delay: every robot's :class:`PeriodTable`
    over its β range [lo_k, hi], evaluated for a batch of cycles at once."""

    def __init__(self, cell: Cell, T_b_s: float, lo, hi: float, points: int = TABLE_POINTS):
        lo = np.broadcast_to(np.asarray(lo, dtype=float), (len(cell.robots),))
        self.cell = cell
        self.tables = tuple(
            period_table(cell, k, T_b_s, float(lo[k]), hi, points) for k in range(len(lo))
        )
        tm = cell.timing
        self.nominal_s = tm.t_gc_s + tm.t_t_s  # the cycle time t_gc + t_t [s]

    @property
    def error_rel(self) -> float:
        """The largest estimated relative error of the robots' tables."""
        return max(t.error_rel for t in self.tables)

    def evaluate(self, beta: np.ndarray) -> BatchCycles:
        """The cycles at ``beta`` (N, n): every robot's columns and timing, and the cycle's
        lateness as :class:`~energy_sim.cell.cycle.CellCycles` rules it (only a late
        robot's own longer period counts)."""

        def robot(k: int, b: np.ndarray):
            table = self.tables[k]
            return table.lookup(b), table.timing(b)

        return _cycles(beta, robot, self.nominal_s)


def _cycles(beta: np.ndarray, robot, nominal) -> BatchCycles:
    """The N cycles at ``beta`` (N, n) from ``robot(k, β (N,))`` → (columns (N, C),
    :class:`Timing`) of each robot, late by :func:`batch_cycles`'s rule."""
    N, n = beta.shape
    values = np.empty((N, n, len(COLUMNS)))
    period = np.empty((N, n))
    forbidden = np.empty((N, n), dtype=bool)
    cycles = np.empty((N, n), dtype=np.int64)
    for k in range(n):
        values[:, k], tm = robot(k, np.ascontiguousarray(beta[:, k]))
        period[:, k], forbidden[:, k], cycles[:, k] = tm
    return batch_cycles(values, period, forbidden, cycles, nominal)


def batch_cycles(values, period, forbidden, cycles, nominal) -> BatchCycles:
    """N cycles from their robots' columns and timing (each (N, n)), late as
    :class:`~energy_sim.cell.cycle.CellCycles` rules it (only a late robot's own longer
    period counts); ``nominal`` the cycle time t_gc + t_t [s], one or (N,)."""
    N = period.shape[0]
    nominal = np.asarray(nominal, dtype=float)
    column = nominal[:, None] if nominal.ndim else nominal
    late = forbidden & (period > column + CYCLE_LATE_TOL_S)
    any_late = late.any(axis=1)
    excess = np.zeros(N)  # on time: exactly 0, never -0.0
    cycle_time = np.broadcast_to(nominal, (N,)).copy()
    if any_late.any():
        worst = np.where(late, period, -np.inf).max(axis=1)
        excess = np.where(any_late, worst - nominal, 0.0)
        cycle_time = np.where(any_late, period.max(axis=1), nominal)
    return BatchCycles(values, period, forbidden, cycles, late, cycle_time, excess)


class DrawnTable:
    """Robot ``k``'s period at a drawn cell timing (production variability), from the
    table of the scenario's timing and a correction.

    A draw changes the standstills and t_t, never the moves
    (:mod:`~energy_sim.cell.variability`): the period's columns move by a small,
    smooth amount — the standstills' and the wait at home's energy, and the
    inverters' average-current part of every sample (Meike (22), the fans of the
    drawn timing's reference cycle) — except where the timing switches (the
    forbidden zone's edge, the brakes at home closing), which the draw moves. So
    the correction Δ(β) = exact period at the drawn timing − ``base`` table is
    evaluated exactly at :data:`CORRECTION_POINTS` knots geometric over [lo, hi]
    and at both sides of every switch of either timing (bisected to
    :data:`JUMP_ATOL`), and interpolated linearly in 1/β between them. The
    timing itself (period, late flag, brake cycles) is the drawn timing's exactly
    (:class:`ProgramTiming`). Where the periodic DC-bus state at the period start
    turns from idle to charged (the wait at home too short to discharge it: the
    phases bend, the energy the bus carries moving between the program and the
    hold), both sides are located, in the base table (to :data:`JUMP_ATOL`) and in
    the drawn timing (to :data:`BUS_ATOL`), and become knots too.

    On the bundled cell against the exact evaluation at the drawn timing (T_b =
    1 s and 5 s): a period's energy within 2.8e-7 of itself with typical
    variability (``variability=True``), within 3.8e-7 with standstills ×0.5–2 or
    t_t from 0 to 1 s; the parts by phase within ~1.1e-5 of the period's energy
    with typical variability (as the base table), up to ~7e-5 with standstills
    ×0.5–2 — the sample at the move home's end falls differently at each timing,
    a saw-tooth of the split the total does not see (docs/envs.md).
    :attr:`error_rel` estimates the energy's error (twice the base table's
    estimate plus the correction's own; an estimate, not a bound: measured up
    to 3.1× below the error).
    """

    def __init__(
        self,
        base: PeriodTable,
        cell: Cell,
        k: int,
        lo: float,
        hi: float,
        points: int = CORRECTION_POINTS,
    ) -> None:
        if not base.lo <= lo <= hi <= base.hi:
            raise ParameterError(
                f"beta range [{lo!r}, {hi!r}]: must lie in the base table's "
                f"[{base.lo!r}, {base.hi!r}]"
            )
        robot: CellRobot = cell.robots[k]
        tm = cell.timing
        self.lo, self.hi = float(lo), float(hi)

        def energy(b: float) -> PeriodEnergy:
            return robot.energy(b, base.T_b_s, tm)

        top = energy(self.hi)
        self.program = ProgramTiming.of(robot, tm, base.T_b_s, top)
        if lo == hi:
            betas, energies = np.array([self.hi]), [top]
        else:
            betas = np.geomspace(self.lo, self.hi, points)
            betas[0], betas[-1] = self.lo, self.hi
            # both sides of the drawn timing's switches and of the base table's switches
            # and bus edges: the correction jumps or bends where either timing does
            drawn = timing_switches(lambda b: _state(self.program.timing(b)), betas)
            pairs = [(a, b) for _, a, b in drawn] + [*base.switches, *base.bus_switches]
            inside = [x for pair in pairs for x in pair if self.lo < x < self.hi]
            betas = np.unique(np.concatenate([betas, inside]))
            energies = [top if b == self.hi else energy(b) for b in betas.tolist()]
            # and of the drawn timing's own bus edge (located among these knots)
            extra = _bus_switches(betas, energies, energy, BUS_ATOL)
            if extra:
                xs = [*betas.tolist(), *(x for a, b, _, _ in extra for x in (a, b))]
                ps = [*energies, *(p for _, _, pa, pb in extra for p in (pa, pb))]
                order = np.argsort(xs, kind="stable")
                betas = np.array(xs)[order]
                energies = [ps[i] for i in order.tolist()]
        rows = np.array([_row(p) for p in energies])
        self.beta = betas
        self.delta = rows - base.lookup(betas)  # (K, C) [J]
        E = rows[:, :N_PARTS].sum(axis=1)
        # the correction carries the base table's error at its knots, and the base table
        # errs between them: twice the base's, plus the correction's own
        self.error_rel = 2.0 * base.error_rel + _correction_error(betas, self.delta, E)


def _bus_idle(p: PeriodEnergy) -> bool:
    """The period starts from an idle DC bus (its wait at home discharged it)."""
    return p.start.m_J == 0.0 and p.start.gamma_D == 0


def _bus_switches(betas, energies, energy, atol: float):
    """Where the periodic DC-bus start state switches between idle and charged (a
    kink of the phases: the energy the bus carries into the next period moves
    between the program and the hold at home), located among ``betas`` (with their
    exact ``energies``) and bisected with ``energy`` to ``atol`` in β: each as
    (a, b, energy at a, energy at b)."""
    idle = [_bus_idle(p) for p in energies]
    out = []
    for j in range(len(idle) - 1):
        if idle[j] == idle[j + 1]:
            continue
        a, b, pa, pb = float(betas[j]), float(betas[j + 1]), energies[j], energies[j + 1]
        while b - a > atol:
            x = 0.5 * (a + b)
            p = energy(x)
            if _bus_idle(p) == idle[j]:
                a, pa = x, p
            else:
                b, pb = x, p
        if pa is not energies[j] or pb is not energies[j + 1]:
            out.append((a, b, pa, pb))
    return out


def _correction_error(betas, delta, E) -> float:
    """The correction's interpolation error, estimated as :meth:`PeriodTable._error_estimate`
    does (every other knot from its neighbours errs ~4× the full grid's), relative to E."""
    if len(betas) < 3:
        return 0.0
    u = 1.0 / betas
    d = delta[:, :N_PARTS].sum(axis=1)
    w = (u[1:-1] - u[:-2]) / (u[2:] - u[:-2])
    coarse = d[:-2] * (1.0 - w) + d[2:] * w
    return float(np.max(np.abs(coarse - d[1:-1]) / np.abs(E[1:-1]))) / 4.0


class DrawnTables:
    """N cells, each at its own drawn timing (:class:`DrawnTable` per robot), evaluated
    for a batch of cycles at once: env e's cycle from its own tables and timing.

    ``base``: the robots' tables at the scenario's timing (over the action's whole
    β range). :meth:`set` installs env e's draw; :meth:`evaluate` then gives the
    numbers of :class:`CellTables` for each env's cell (one env: a single env's).
    """

    def __init__(self, base: tuple[PeriodTable, ...], num_envs: int) -> None:
        self.base = base
        self.num_envs = N = int(num_envs)
        n = len(base)
        self._error_rel = np.zeros((N, n))  # each env's tables' estimates
        self._K = 0
        self._alloc(CORRECTION_POINTS + 8)
        self.nominal_s = np.full(N, np.nan)
        self.window_s = np.full(N, np.nan)
        self.t_t_s = np.full(N, np.nan)
        self._duration: list[np.ndarray | None] = [None] * n
        self._wait_cycles = np.zeros((N, n), dtype=np.int64)

    def _alloc(self, K: int) -> None:
        """Room for K knots per env and robot (grown, the knots kept)."""
        N, n, C = self.num_envs, len(self.base), len(COLUMNS)
        u = np.full((n, N, K), np.inf)
        d = np.zeros((n, N, K, C))
        count = np.zeros((n, N), dtype=np.int64)
        if self._K:
            u[:, :, : self._K], d[:, :, : self._K] = self._u, self._d
            count[:] = self._count
        self._u, self._d, self._count, self._K = u, d, count, K

    def set(self, e: int, tables: list[DrawnTable]) -> None:
        """Env ``e``'s cell: one :class:`DrawnTable` per robot (of one drawn cell)."""
        K = max(len(t.beta) for t in tables)
        if K > self._K:
            self._alloc(K + 8)
        for k, t in enumerate(tables):
            m = len(t.beta)
            self._u[k, e, :m] = 1.0 / t.beta[::-1]  # ascending in 1/β
            self._u[k, e, m:] = np.inf
            self._d[k, e, :m] = t.delta[::-1]
            self._count[k, e] = m
            p = t.program
            if self._duration[k] is None:
                self._duration[k] = np.zeros((self.num_envs, len(p.scaled)))
            self._duration[k][e] = p.duration_s
            self._wait_cycles[e, k] = p.wait_cycles
            self._error_rel[e, k] = t.error_rel
        p = tables[0].program  # the cell's timing: every robot's the same
        self.window_s[e] = p.window_s
        self.t_t_s[e] = p.t_t_s
        self.nominal_s[e] = p.window_s  # the cycle time t_gc + t_t [s]

    @property
    def error_rel(self) -> np.ndarray:
        """(N,) each env's largest estimated relative error over its robots."""
        return self._error_rel.max(axis=1)

    def _correction(self, k: int, beta: np.ndarray) -> np.ndarray:
        """(N, C) robot k's correction at each env's β: linear in 1/β between its knots."""
        u, d, count = self._u[k], self._d[k], self._count[k]
        rows = np.arange(self.num_envs)
        x = 1.0 / beta
        i = (u <= x[:, None]).sum(axis=1) - 1
        i = np.minimum(np.maximum(i, 0), np.maximum(count - 2, 0))
        j = np.minimum(i + 1, count - 1)
        u0, u1 = u[rows, i], u[rows, j]
        d0, d1 = d[rows, i], d[rows, j]
        span = u1 - u0
        t = np.divide(x - u0, span, out=np.zeros_like(x), where=span > 0.0)
        return d0 + t[:, None] * (d1 - d0)

    def evaluate(self, beta: np.ndarray) -> BatchCycles:
        """The cycles at ``beta`` (N, n), env e's at its own drawn timing."""
        return _cycles(beta, self._robot, self.nominal_s)

    def _robot(self, k: int, b: np.ndarray) -> tuple[np.ndarray, Timing]:
        """Robot k's columns (N, C) and timing at each env's β ``b`` (N,)."""
        table = self.base[k]
        program = ProgramTiming(
            self._duration[k],
            table.program.scaled,
            self.window_s,
            self.t_t_s,
            table.program.T_close_s,
            self._wait_cycles[:, k],
        )
        return table.lookup(b) + self._correction(k, b), program.timing(b)


class BatchCycles(NamedTuple):
    """N cycles of the cell (n robots): what :meth:`CellTables.evaluate` gives."""

    values: np.ndarray  #: (N, n, C) the :data:`COLUMNS` [J]
    period_s: np.ndarray  #: (N, n) [s]
    forbidden: np.ndarray  #: (N, n) the program ends after t_gc
    brake_cycles: np.ndarray  #: (N, n) int64
    late: np.ndarray  #: (N, n) the robot's period exceeds the nominal cycle
    cycle_time_s: np.ndarray  #: (N,) the longest period if late, else the nominal [s]
    excess_s: np.ndarray  #: (N,) cycle time − nominal (0 on time) [s]


__all__ = (
    "COLUMNS",
    "TABLE_POINTS",
    "BatchCycles",
    "CellTables",
    "DrawnTable",
    "DrawnTables",
    "PeriodTable",
    "ProgramTiming",
    "Timing",
    "period_table",
)
