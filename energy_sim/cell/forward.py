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

from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from energy_sim.cell.layout import RobotPlacement, compose_cell
from energy_sim.cell.period import Cell
from energy_sim.drive.chain import PowerTrace, simulate_drive
from energy_sim.drive.ledger import EnergyLedger, energy_ledger
from energy_sim.drive.recorder import RecordingBank
from energy_sim.dynamics.forward import ForwardLoop, ModelEvent, rollout_record
from energy_sim.dynamics.loads import JointLoads
from energy_sim.dynamics.servo import servo_ctrl
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import Motion, ProgramPlan
from energy_sim.motion.trajectory import check_override
from energy_sim.robot.columns import axis_columns
from energy_sim.robot.forward import (
    ForwardSettings,
    applied_loads,
    build_servo_model,
    check_stability,
)
from energy_sim.robot.reference import ProgramReference, grid, payload_events, program_reference
from energy_sim.robot.tracking import TrackingReport, tracking_report

#: References (the program at one β on the grid) kept per robot, least recently used out.
REFERENCES_PER_ROBOT = 4


class ForwardPeriod(NamedTuple):
    """One robot's period at (β, T_b) simulated forward."""

    name: str
    beta: float
    T_b_s: float
    period_s: float
    trace: PowerTrace  #: the drive chain over the N physics steps
    ledger: EnergyLedger
    E_inverse_J: float  #: the same period in the inverse mode (CellRobot.energy)
    tracking: TrackingReport
    motion: Motion  #: the motion followed (N + 1 instants)
    tau_m: np.ndarray  #: (N + 1, 6) applied motor torque [N·m]
    plan: ProgramPlan
    piece: np.ndarray  #: (N + 1,) payload index carried
    q_ref: np.ndarray | None = None  #: (N + 1, 6) the reference tracked [rad]

    @property
    def E_J(self) -> float:
        return self.ledger.E_ac_J


class CellForward:
    """The cell's robots in one servo-driven MuJoCo model (built once).

    ``placements``: base poses (and start payloads) of the robots, in the
    order of ``cell.robots`` (default: each robot at the origin — the joint
    dynamics do not depend on the base pose); ``dt_s``: the largest physics step.
    """

    def __init__(
        self,
        cell: Cell,
        settings: ForwardSettings | None = None,
        dt_s: float = 1e-3,
        placements: Sequence[RobotPlacement] | None = None,
    ) -> None:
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
        self._refs: OrderedDict[tuple[int, float], tuple[ProgramPlan, ProgramReference]] = (
            OrderedDict()
        )

    def reference(self, k: int, beta: float) -> tuple[ProgramPlan, ProgramReference]:
        """Robot k's program at override β of the move home on the grid (cached)."""
        beta = check_override(beta, f"{self.cell.robots[k].name} beta")
        key = (k, beta)
        if key not in self._refs:
            robot = self.cell.robots[k]
            plan = robot.robot.plan(robot.program, home_override=beta)
            ref = program_reference(robot.robot, plan, self.t)
            check_stability(robot.robot, plan, ref, self.servo.gains[k], self.h, robot.name)
            self._refs[key] = (plan, ref)
            # ~15 MB each for a 50 s period: the latest REFERENCES_PER_ROBOT per robot
            while len(self._refs) > REFERENCES_PER_ROBOT * len(self.cell.robots):
                self._refs.popitem(last=False)
        self._refs.move_to_end(key)
        return self._refs[key]

    def run(
        self, betas: Sequence[float], T_b_s: Sequence[float], loop: str | None = None
    ) -> tuple[ForwardPeriod, ...]:
        """Every robot's period at its (β, T_b), simulated forward together.

        ``loop``: "coupled" (the drive bank in the step hook) or "recorded"
        (``mujoco.rollout``, then the whole-trace drive); default the settings'.
        """
        loop = self.settings.loop if loop is None else loop
        if loop not in ("coupled", "recorded"):
            raise ParameterError(f"loop = {loop!r}: must be 'coupled' or 'recorded'")
        robots, tm, sm = self.cell.robots, self.cell.timing, self.servo
        R = len(robots)
        if len(betas) != R or len(T_b_s) != R:
            raise ParameterError(f"betas, T_b_s: need one value per robot ({R})")
        N = len(self.t) - 1
        ctrl = np.zeros((N + 1, sm.model.nu))
        gamma = np.zeros((N, R), dtype=np.int8)
        events: dict[int, list[ModelEvent]] = {}
        inverse, refs = [], []
        for k, robot in enumerate(robots):
            period = robot.energy(betas[k], T_b_s[k], tm)  # the inverse mode's period
            if abs(period.period_s - self.period_s) > 1e-9:
                raise ParameterError(
                    f"robot {robot.name}: beta = {betas[k]!r} gives a period of "
                    f"{period.period_s:.3f} s (forbidden zone); a forward cell run needs every "
                    f"robot's period to be t_gc + t_t = {self.period_s:.3f} s"
                )
            plan, ref = self.reference(k, period.beta)
            cols = sm.axes.actuator[k]
            ctrl[:, cols] = servo_ctrl(
                ref.tau_ff, ref.motion.q, ref.v, sm.gains[k], robot.robot.gear
            )
            gamma[:, k] = self.t[:-1] < period.t_close_s - 1e-12  # Meike (35)
            for step, edits in payload_events(
                robot.robot, plan, ref.piece, self.placements[k].prefix
            ).items():
                events.setdefault(step, []).extend(edits)
            inverse.append(period)
            refs.append((plan, ref))
        q0 = np.array([ref.motion.q[0] for _, ref in refs])
        drives = [r.params.drive for r in robots]
        avg = [r.fan_currents(tm) for r in robots]
        starts = [p.start for p in inverse]
        if loop == "coupled":
            bank = RecordingBank(drives, self.h, N, avg=avg, bus_states=starts)
            rec = ForwardLoop(
                sm.model, sm.axes, ctrl, q0, hook=bank, gamma_br=gamma, events=events
            ).run()
            traces = bank.traces()
        else:
            rec = rollout_record(sm.model, sm.axes, ctrl, q0, events=events)
            traces = tuple(
                simulate_drive(
                    drives[k],
                    self.h,
                    rec.tau_m[:N, k],
                    rec.omega_m[:N, k],
                    gamma[:, k],
                    avg=avg[k],
                    bus_state=starts[k],
                )
                for k in range(R)
            )
        out = []
        for k, robot in enumerate(robots):
            plan, ref = refs[k]
            motion = ref.motion._replace(q=rec.q[:, k], qd=rec.qd[:, k], qdd=rec.qdd[:, k])
            ledger = energy_ledger(traces[k])
            tracking = tracking_report(
                motion.q,
                ref.motion.q,
                rec.tau_m[:N, k],
                sm.peak_Nm[k],
                self.h,
                ref.tau_inverse[:N],
                ref.motion.APPL_RUN[:N],
                ledger.E_ac_J,
                inverse[k].E_J,
                replace(self.settings, loop=loop),
            )
            out.append(
                ForwardPeriod(
                    robot.name,
                    inverse[k].beta,
                    float(T_b_s[k]),
                    self.period_s,
                    traces[k],
                    ledger,
                    inverse[k].E_J,
                    tracking,
                    motion,
                    rec.tau_m[:, k].copy(),
                    plan,
                    ref.piece,
                    ref.motion.q,
                )
            )
        return tuple(out)


def forward_loads(cell: Cell, k: int, run: ForwardPeriod) -> JointLoads:
    """Robot k's joint loads of its forward ``run``: the applied motor torque split up."""
    robot = cell.robots[k].robot
    return applied_loads(robot, run.plan, run.piece, run.motion, run.tau_m)


def forward_axis_columns(cell: Cell, k: int, run: ForwardPeriod) -> dict[str, np.ndarray]:
    """Per-axis trace columns of robot k's forward ``run``."""
    return axis_columns(run.motion, forward_loads(cell, k, run), run.trace)
