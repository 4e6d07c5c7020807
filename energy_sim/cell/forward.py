"""The welding cell run forward: all robots in one composed MuJoCo model, one drive bank.

The study (β_opt, O1-O6) keeps using the fast inverse path; the strategies'
chosen (β, T_b) per robot are then simulated forward here, beside the
inverse-mode energies. The robots stand in one composed model
(:func:`~energy_sim.cell.layout.compose_cell`, contacts off — they do not touch):
one ``mj_step`` advances the whole cell, and the drive chains of all robots are
one :class:`~energy_sim.drive.recorder.RecordingBank`, stepped through the
forward loop's hook with every robot's torques and speeds at once (the
streaming face an environment or a recording uses). Mechanically the robots
are independent, so the composed run equals separate runs (to the
constraint solver's tolerance, ~1e-11 rad: tested).

Each robot's period is the inverse mode's (:meth:`CellRobot.energy`): the
program planned at β, then the wait at home; the brakes open until T_b after
the arrival, the DC bus starting from the inverse period's periodic state and
the fans at the O1 cycle's average currents (docs/decisions.md). The robots'
periods must be equal (t_gc + t_t, i.e. β inside β_valid).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from energy_sim.cache import LRUCache
from energy_sim.cell.layout import RobotPlacement, compose_cell
from energy_sim.cell.period import Cell
from energy_sim.drive.brakes import BrakeSchedule, brakes_open
from energy_sim.drive.chain import PowerTrace
from energy_sim.drive.ledger import EnergyLedger
from energy_sim.drive.recorder import RecordingBank
from energy_sim.dynamics.forward import (
    CHUNK_STEPS,
    ForwardLoop,
    ModelEvent,
    rollout_record,
    split_rollout_record,
)
from energy_sim.dynamics.loads import JointLoads, MotorLoads
from energy_sim.dynamics.servo import servo_ctrl
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import Motion, ProgramPlan
from energy_sim.motion.trajectory import check_override
from energy_sim.period.model import PeriodPlan
from energy_sim.robot.columns import axis_columns
from energy_sim.robot.forward import (
    FORWARD_LOOPS,
    ForwardSettings,
    ServoModel,
    applied_loads,
    build_servo_model,
    check_stability,
)
from energy_sim.robot.pipeline import RobotResult, StageRecords, robot_run
from energy_sim.robot.reference import ProgramReference, grid, payload_events, program_reference
from energy_sim.robot.tracking import TrackingReport, tracking_report

#: References (the program at one β on the grid) kept per robot, least recently used out.
REFERENCES_PER_ROBOT = 4
#: Threads of the "chunked" loop's rollout (this machine's cores, at most one per robot).
SPLIT_THREADS = max(1, os.cpu_count() or 1)


class ForwardPeriod(NamedTuple):
    """One robot's period simulated forward: its run through the one pipeline."""

    name: str
    beta: float  #: the move home's override (Meike's β)
    T_b_s: float
    period_s: float
    run: RobotResult  #: the stage records, the trace and the tracking report of the period
    E_inverse_J: float  #: the same period in the inverse mode (CellRobot.energy)
    piece: np.ndarray  #: (N + 1,) payload index carried
    plan_: PeriodPlan | None = None  #: the period's scales and brake delays

    @property
    def trace(self) -> PowerTrace:
        """The drive chain over the N physics steps."""
        return self.run.trace

    @property
    def ledger(self) -> EnergyLedger:
        return self.run.ledger

    @property
    def tracking(self) -> TrackingReport:
        return self.run.tracking

    @property
    def motion(self) -> Motion:
        """The motion followed (N + 1 instants)."""
        return self.run.motion

    @property
    def tau_m(self) -> np.ndarray:
        """(N + 1, 6) applied motor torque [N·m]."""
        return self.run.motor.tau_m

    @property
    def plan(self) -> ProgramPlan:
        return self.run.plan

    @property
    def q_ref(self) -> np.ndarray | None:
        """(N + 1, 6) the reference tracked [rad]."""
        return self.run.q_ref

    @property
    def E_J(self) -> float:
        return self.ledger.E_ac_J


class CellForward:
    """The cell's robots in one servo-driven MuJoCo model (built once).

    ``placements``: base poses (and start payloads) of the robots, in the
    order of ``cell.robots`` (default: each robot at the origin — the joint
    dynamics do not depend on the base pose); ``dt_s``: the largest physics step;
    ``mechanics``: the ``"chunked"`` loop's — ``"composed"`` (default: the one model,
    bit for bit the coupled loop) or ``"split"`` (one model per robot on all cores,
    :meth:`split_models`: faster where there are more cores than two, the energies
    within ~2e-10 of the coupled loop's; docs/forward.md).
    """

    def __init__(
        self,
        cell: Cell,
        settings: ForwardSettings | None = None,
        dt_s: float = 1e-3,
        placements: Sequence[RobotPlacement] | None = None,
        mechanics: str = "composed",
    ) -> None:
        if mechanics not in ("composed", "split"):
            raise ParameterError(f"mechanics = {mechanics!r}: must be 'composed' or 'split'")
        self.mechanics = mechanics
        self.cell = cell
        self.settings = ForwardSettings() if settings is None else settings
        self.dt_s = float(dt_s)
        robots = cell.robots
        if placements is None:
            placements = tuple(
                RobotPlacement(r.name, payload=r.params.payload, balancer=r.params.balancer)
                for r in robots
            )
        placements = tuple(placements)
        if [p.name for p in placements] != [r.name for r in robots]:
            raise ParameterError(
                f"placements: names {[p.name for p in placements]} must be the cell's robots "
                f"{[r.name for r in robots]} in order"
            )
        for p, r in zip(placements, robots, strict=True):
            if p.payload != r.params.payload or p.balancer != r.params.balancer:
                raise ParameterError(
                    f"placements: robot {p.name}'s payload and balancer must be its robot's"
                )
        self.placements = placements
        self.period_s = cell.timing.t_gc_s + cell.timing.t_t_s
        self.t, self.h = grid(self.period_s, self.dt_s)
        root = compose_cell(placements, with_static_parts=False)
        starts = [r.plan.home_pose for r in robots]
        self.servo = build_servo_model(
            root.to_xml_string(),
            root.get_assets(),
            [(p.prefix, r.robot, q0) for p, r, q0 in zip(placements, robots, starts, strict=True)],
            self.settings.servo,
            self.h,
        )
        self._split: tuple[ServoModel, ...] | None = None  # the "chunked" loop's models
        # ~15 MB per reference of a 50 s period: the latest REFERENCES_PER_ROBOT per robot
        self._refs: LRUCache[tuple, tuple[ProgramPlan, ProgramReference]] = LRUCache(
            REFERENCES_PER_ROBOT * len(robots)
        )

    def reference(
        self, k: int, scales: Sequence[float] | float
    ) -> tuple[ProgramPlan, ProgramReference]:
        """Robot k's program on the grid (cached): its moves at the time ``scales`` (one per
        move), or a number: the move home at that override β, the other moves at 1."""
        robot = self.cell.robots[k]
        if np.ndim(scales) == 0:
            scales = robot.model.home_scales(check_override(scales, f"{robot.name} beta"))
        key = (k, tuple(float(check_override(b, f"{robot.name} scales")) for b in scales))

        def make():
            plan = robot.robot.plan(robot.program, scales=list(key[1]))
            ref = program_reference(robot.robot, plan, self.t)
            check_stability(robot.robot, plan, ref, self.servo.gains[k], self.h, robot.name)
            return plan, ref

        return self._refs.get_or_make(key, make)

    def run(
        self, betas: Sequence[float], T_b_s: Sequence[float], loop: str | None = None
    ) -> tuple[ForwardPeriod, ...]:
        """Every robot's period at its (β, T_b) of Meike's strategies, simulated forward."""
        robots, tm = self.cell.robots, self.cell.timing
        if len(betas) != len(robots) or len(T_b_s) != len(robots):
            raise ParameterError(f"betas, T_b_s: need one value per robot ({len(robots)})")
        plans = [r.home_plan(b, T, tm) for r, b, T in zip(robots, betas, T_b_s, strict=True)]
        return self.run_plans(plans, loop, betas=[float(b) for b in betas], T_b_s=list(T_b_s))

    def run_plans(
        self, plans: Sequence[PeriodPlan], loop: str | None = None, **labels
    ) -> tuple[ForwardPeriod, ...]:
        """Every robot's period at its :class:`~energy_sim.period.model.PeriodPlan` (a time
        scale per move, the brake delays), simulated forward together.

        ``loop``: "coupled" (the drive bank in the step hook), "recorded"
        (``mujoco.rollout``, then the whole-trace drive) or "chunked" (``mujoco.rollout``
        a chunk of steps at a time, the drive bank over every step of each chunk: the
        coupled loop's numbers bit for bit; with ``mechanics="split"`` one model per
        robot, :meth:`split_models`, all in one rollout call per chunk on up to
        :data:`SPLIT_THREADS` threads); default the settings'.
        """
        loop = self.settings.loop if loop is None else loop
        if loop not in FORWARD_LOOPS:
            raise ParameterError(f"loop = {loop!r}: must be 'coupled', 'recorded' or 'chunked'")
        robots, tm, sm = self.cell.robots, self.cell.timing, self.servo
        R = len(robots)
        if len(plans) != R:
            raise ParameterError(f"plans: need one per robot ({R})")
        N = len(self.t) - 1
        ctrl = np.zeros((N + 1, sm.model.nu))
        gamma = np.zeros((N, R), dtype=np.int8)
        events: dict[int, list[ModelEvent]] = {}
        robot_events: list[dict[int, list[ModelEvent]]] = []
        inverse, refs = [], []
        for k, (robot, plan) in enumerate(zip(robots, plans, strict=True)):
            period = robot.timed(tm).evaluate(plan)  # the inverse mode's period
            if abs(period.period_s - self.period_s) > 1e-9:
                raise ParameterError(
                    f"robot {robot.name}: its plan gives a period of {period.period_s:.3f} s "
                    "(late: the forbidden zone); a forward cell run needs every robot's "
                    f"period to be t_gc + t_t = {self.period_s:.3f} s"
                )
            program, ref = self.reference(k, plan.scales.tolist())
            ctrl[:, sm.axes.actuator[k]] = servo_ctrl(
                ref.tau_ff, ref.motion.q, ref.v, sm.gains[k], robot.robot.gear
            )
            gamma[:, k] = brakes_on_grid(program, plan, self.t[:-1])
            mine = payload_events(robot.robot, program, ref.piece, self.placements[k].prefix)
            robot_events.append(mine)
            for step, edits in mine.items():
                events.setdefault(step, []).extend(edits)
            inverse.append(period)
            refs.append((program, ref))
        q0 = np.array([ref.motion.q[0] for _, ref in refs])
        drives = [r.params.drive for r in robots]
        avg = [r.fan_currents(tm) for r in robots]
        starts = [p.start for p in inverse]
        traces: list[PowerTrace | None] = [None] * R
        if loop == "coupled":
            bank = RecordingBank(drives, self.h, N, avg=avg, bus_states=starts)
            rec = ForwardLoop(
                sm.model, sm.axes, ctrl, q0, hook=bank, gamma_br=gamma, events=events
            ).run()
            traces = list(bank.traces())
        elif loop == "chunked":
            bank = RecordingBank(drives, self.h, N, avg=avg, bus_states=starts)
            if self.mechanics == "split":
                rec = self._chunked(ctrl, q0, robot_events, bank.chunk_hook(gamma))
            else:
                rec = rollout_record(
                    sm.model,
                    sm.axes,
                    ctrl,
                    q0,
                    events=events,
                    chunk_steps=CHUNK_STEPS,
                    on_chunk=bank.chunk_hook(gamma),
                )
            traces = list(bank.traces())
        else:
            rec = rollout_record(sm.model, sm.axes, ctrl, q0, events=events)
        settings = replace(self.settings, loop=loop)
        return tuple(
            self._period(
                k,
                refs[k],
                rec,
                gamma[:, k],
                traces[k],
                avg[k],
                starts[k],
                inverse[k],
                plans[k],
                settings,
                labels,
            )
            for k in range(R)
        )

    def split_models(self) -> tuple[ServoModel, ...]:
        """One servo model per robot (its placement alone, as the composed model is built),
        built on first use: the ``"chunked"`` loop's mechanics. The robots never touch, so
        a robot's model follows the composed one to the solver's tolerance (~4e-11 rad
        on the bundled cell: the composed model's sums run over all robots' dofs)."""
        if self._split is None:
            out = []
            for p, robot in zip(self.placements, self.cell.robots, strict=True):
                root = compose_cell([p], with_static_parts=False)
                spec = [(p.prefix, robot.robot, robot.plan.home_pose)]
                out.append(
                    build_servo_model(
                        root.to_xml_string(), root.get_assets(), spec, self.settings.servo, self.h
                    )
                )
            self._split = tuple(out)
        return self._split

    def split_ctrls(self, ctrl: np.ndarray) -> list[np.ndarray]:
        """The composed model's controls (N + 1, nu) as each robot's own model takes them."""
        out = []
        for k, m in enumerate(self.split_models()):
            c = np.zeros((ctrl.shape[0], m.model.nu))
            c[:, m.axes.actuator[0]] = ctrl[:, self.servo.axes.actuator[k]]
            out.append(c)
        return out

    def _chunked(self, ctrl, q0, robot_events, on_chunk, threads=None):
        """The ``"chunked"`` loop on the robots' own models: one rollout call per chunk,
        then ``on_chunk`` (the drive bank's :meth:`~RecordingBank.chunk_hook`)."""
        models = self.split_models()
        return split_rollout_record(
            [m.model for m in models],
            [m.axes for m in models],
            self.split_ctrls(ctrl),
            q0,
            events=robot_events,
            nthread=min(SPLIT_THREADS if threads is None else threads, len(models)),
            on_chunk=on_chunk,
        )

    def _period(self, k, ref_, rec, gamma, trace, avg, start, inverse, plan, settings, labels):
        """Robot k's ForwardPeriod through the one pipeline (:func:`robot_run`)."""
        robot = self.cell.robots[k]
        program, ref = ref_
        N = len(self.t) - 1
        motion = ref.motion._replace(q=rec.q[:, k], qd=rec.qd[:, k], qdd=rec.qdd[:, k])
        loads = applied_loads(robot.robot, program, ref.piece, motion, rec.tau_m[:, k])
        brakes = BrakeSchedule(gamma, *_switching(gamma))
        stages = StageRecords(motion, loads, MotorLoads(rec.tau_m[:, k], rec.omega_m[:, k]), brakes)
        run = robot_run(
            robot.robot,
            program,
            stages,
            trace,
            dt_s=self.h,
            avg=avg,
            bus_state=start,
            dynamics="forward",
            q_ref=ref.motion.q,
        )
        tracking = tracking_report(
            motion.q,
            ref.motion.q,
            rec.tau_m[:N, k],
            self.servo.peak_Nm[k],
            self.h,
            ref.tau_inverse[:N],
            ref.motion.APPL_RUN[:N],
            run.ledger.E_ac_J,
            inverse.E_J,
            settings,
        )
        betas, T_b = labels.get("betas"), labels.get("T_b_s")
        return ForwardPeriod(
            robot.name,
            float(betas[k]) if betas else math.nan,
            float(T_b[k]) if T_b else math.nan,
            self.period_s,
            dataclasses.replace(run, tracking=tracking),
            inverse.E_J,
            ref.piece,
            plan,
        )


def _switching(gamma: np.ndarray) -> tuple[int, int]:
    """(closings, openings) of a brake state sequence (the state before it: closed)."""
    changes = np.diff(gamma.astype(np.int8), prepend=np.int8(0))
    return int(np.count_nonzero(changes < 0)), int(np.count_nonzero(changes > 0))


def brakes_on_grid(program: ProgramPlan, plan: PeriodPlan, t: np.ndarray) -> np.ndarray:
    """γ_br (Meike (35)) of a period at ``plan`` at the instants ``t`` [s]: open while moving
    and in process standstills; in a wait standstill until its delay after its start; at
    home until the delay after the arrival. ``program``: the program planned at the
    plan's scales (its segments' instants)."""
    gamma = np.ones(len(t), dtype=np.int8)
    waits = iter(plan.delays[:-1].tolist())
    for seg in program.segments:
        if seg.standstill_kind == "wait":
            delay = next(waits)
            rows = (t >= seg.t_start) & (t < seg.t_end)
            gamma[rows] = brakes_open(t[rows] - seg.t_start, delay)
    home = t >= program.duration_s
    gamma[home] = brakes_open(t[home] - program.duration_s, float(plan.delays[-1]))
    return gamma


#: Forward cycles remembered per cell (each costs a whole MuJoCo run of the cycle; only
#: the energies and tracking figures are kept, < 10 kB each).
FORWARD_MEMO_SIZE = 64


class ForwardCycle(NamedTuple):
    """What a forward cycle gives an environment (no traces: ~36 MB per robot and cycle)."""

    parts: np.ndarray  #: (n, 4) grid energy [J] by the phases of :class:`PeriodParts`
    ledgers: tuple[EnergyLedger, ...]
    E_inverse_J: np.ndarray  #: (n,) the same periods in the inverse mode [J]
    max_error_rad: np.ndarray  #: (n, 6) the tracking reports' largest errors
    rms_error_rad: np.ndarray  #: (n, 6)
    saturation_s: np.ndarray  #: (n, 6) time at the torque limit [s]


class ForwardCycles:
    """Cycles of one cell simulated forward (a :class:`CellForward` built on first use),
    memoised per (β, T_b) of every robot (bounded LRU)."""

    def __init__(
        self, cell: Cell, settings, dt_s: float, placements, memo_size: int = FORWARD_MEMO_SIZE
    ):
        self.cell = cell
        self._args = (settings, dt_s, placements)
        self._forward: CellForward | None = None
        self._memo: LRUCache[tuple, ForwardCycle] = LRUCache(memo_size)

    def cycle(self, betas: Sequence[float], T_b_s: Sequence[float], inverse) -> ForwardCycle:
        """The cycle at (β, T_b) per robot (every period on time) simulated forward;
        ``inverse``: the same periods in the inverse mode (their phase instants split it)."""
        key = (tuple(float(b) for b in betas), tuple(float(T) for T in T_b_s))

        def make() -> ForwardCycle:
            if self._forward is None:
                self._forward = CellForward(self.cell, *self._args)
            runs = self._forward.run(list(key[0]), list(key[1]))
            return ForwardCycle(
                phase_parts(self.cell, runs, inverse),
                tuple(r.ledger for r in runs),
                np.array([r.E_inverse_J for r in runs]),
                np.array([r.tracking.max_error_rad for r in runs]),
                np.array([r.tracking.rms_error_rad for r in runs]),
                np.array([r.tracking.saturation_s for r in runs]),
            )

        return self._memo.get_or_make(key, make)


def phase_parts(cell: Cell, runs: Sequence[ForwardPeriod], inverse) -> np.ndarray:
    """(n, 4) grid energy [J] of forward periods by the phases of :class:`PeriodParts`.

    Each physics step counts to the phase its start lies in: the program up to
    t_o, the move home up to the arrival, the wait with the brakes open up to
    their closing, then with them closed (the instants of the same periods in
    the inverse mode, ``inverse``: :class:`~energy_sim.cell.period.PeriodEnergy`).
    """
    out = np.zeros((len(runs), 4))
    for k, (run, period) in enumerate(zip(runs, inverse, strict=True)):
        edges = [cell.robots[k].timing.t_o_s, period.t_prog_end_s, period.t_close_s]
        phase = np.searchsorted(edges, run.trace.t, side="right")  # 0..3
        energy = np.asarray(run.trace.P_ac) * run.trace.dt
        out[k] = np.bincount(phase, weights=energy, minlength=4)
    return out


def forward_loads(cell: Cell, k: int, run: ForwardPeriod) -> JointLoads:
    """Robot k's joint loads of its forward ``run``: the applied motor torque split up."""
    robot = cell.robots[k].robot
    return applied_loads(robot, run.plan, run.piece, run.motion, run.tau_m)


def forward_axis_columns(cell: Cell, k: int, run: ForwardPeriod) -> dict[str, np.ndarray]:
    """Per-axis trace columns of robot k's forward ``run``."""
    return axis_columns(run.motion, forward_loads(cell, k, run), run.trace)
