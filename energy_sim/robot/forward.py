"""One robot's program run forward: MuJoCo integrates the arm under servo control.

The forward counterpart of :func:`energy_sim.robot.pipeline.run_program`, producing
the same stage records (:class:`~energy_sim.robot.pipeline.RobotResult`) from what the
simulated robot actually does:

1. the program is planned (Ruckig) and evaluated on the uniform grid of the
   physics step h (:mod:`energy_sim.robot.reference`);
2. the feed-forward is the split inverse dynamics (Meike (4), with the load of
   each piece) plus friction (7) of the *discrete* reference — positions q_k,
   step velocities (q_k − q_{k−1})/h and accelerations their difference over h
   — which is the exact inverse of MuJoCo's semi-implicit Euler step, so the
   feedback only corrects what the model does not predict (friction at
   reversals, saturation);
3. the servo model (:mod:`energy_sim.dynamics.servo`) is stepped by
   :class:`~energy_sim.dynamics.forward.ForwardLoop` with the drive chain as
   the step hook (``loop="coupled"``) or recorded by ``mujoco.rollout`` and
   driven afterwards (``loop="recorded"``); both give the same energies;
4. the motion followed, the applied motor torques (Meike (5a): friction
   included) and the trace form the stage records; :class:`TrackingReport`
   compares them with the reference and the inverse mode.

Payload changes become model edits (:func:`~energy_sim.robot.kr210.apply_payload`)
at the first step of the piece that carries the new load.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import mujoco
import numpy as np

from energy_sim.checks import SCHEMA_CONFIG
from energy_sim.drive.recorder import RecordingBank
from energy_sim.dynamics.forward import (
    CHUNK_STEPS,
    ForwardLoop,
    ServoAxes,
    add_torque_sensors,
    rollout_record,
    servo_axes,
)
from energy_sim.dynamics.loads import JointLoads, MotorLoads
from energy_sim.dynamics.servo import (
    DEFAULT_SERVO,
    ServoGains,
    ServoParams,
    configure_servo,
    loop_spectral_radius,
    mass_matrix,
    servo_ctrl,
    servo_gains,
)
from energy_sim.exceptions import ModelError, ParameterError
from energy_sim.motion.program import Motion, ProgramPlan, ProgramSpec
from energy_sim.robot.kr210 import JOINT_NAMES, load_kr210
from energy_sim.robot.model import RobotModel
from energy_sim.robot.pipeline import (
    RobotResult,
    StageRecords,
    program_brakes,
    program_mechanics,
    robot_run,
    run_program,
)
from energy_sim.robot.reference import (
    ProgramReference,
    grid,
    payload_events,
    program_reference,
)
from energy_sim.robot.tracking import tracking_report

#: Poses per robot at which the discrete servo loop is checked for stability.
STABILITY_POSES = 200


#: How the drive chain meets the mechanics (:class:`ForwardSettings`).
FORWARD_LOOPS = ("coupled", "recorded", "chunked")


@dataclass(frozen=True)
class ForwardSettings:
    """How a forward run is done: the servo loop and how the drive chain is coupled.

    ``loop``: "coupled" — the drive chain receives every physics step through
    the step hook; "recorded" — ``mujoco.rollout`` records the steps and the
    whole-trace drive runs after them (same energies, faster; valid because the
    drive does not act back on the mechanics); "chunked" — ``mujoco.rollout``
    steps the mechanics a chunk of :data:`~energy_sim.dynamics.forward.CHUNK_STEPS`
    steps at a time and the drive receives every physics step of each chunk in one
    compiled call (the coupled loop's numbers bit for bit, at the fast path's
    speed: docs/forward.md).
    """

    __pydantic_config__ = SCHEMA_CONFIG

    servo: ServoParams = DEFAULT_SERVO
    loop: Literal["coupled", "recorded", "chunked"] = "coupled"

    def __post_init__(self) -> None:
        if not isinstance(self.servo, ServoParams):
            raise ParameterError(f"servo = {self.servo!r}: expected ServoParams")
        if self.loop not in FORWARD_LOOPS:
            raise ParameterError(
                f"loop = {self.loop!r}: must be 'coupled', 'recorded' or 'chunked'"
            )


class ServoModel(NamedTuple):
    """A compiled model of R robots with servo actuators and torque sensors."""

    model: mujoco.MjModel
    axes: ServoAxes  #: (R, 6) addresses
    gains: tuple[ServoGains, ...]  #: per robot, joint side
    peak_Nm: np.ndarray  #: (R, 6) motor peak torque (the actuators' force range)


def build_servo_model(
    xml: str,
    assets: dict,
    robots: Sequence[tuple[str, RobotModel, np.ndarray]],
    servo: ServoParams,
    timestep_s: float,
) -> ServoModel:
    """Compile ``xml`` with torque sensors and turn each robot's motors into servos.

    ``robots``: (name prefix, robot, start pose (6,) [rad]) per robot in the
    model; each robot's gains come from the diagonal of its mass matrix at the
    start pose (armature and the start payload included), J_eff,i = M_ii.
    """
    spec = mujoco.MjSpec.from_string(xml, assets=assets)
    add_torque_sensors(spec, [p + j for p, _, _ in robots for j in JOINT_NAMES])
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelError(f"servo model does not compile: {str(exc).strip()}") from None
    axes = servo_axes(model, [[p + j for j in JOINT_NAMES] for p, _, _ in robots])
    qpos = model.qpos0.copy()
    for r, (_, _, q0) in enumerate(robots):
        qpos[axes.qpos[r]] = q0
    M = mass_matrix(model, qpos)
    gains = []
    for r, (_, robot, _) in enumerate(robots):
        g = servo_gains(np.diag(M)[axes.dof[r]], servo)
        fr = robot.params.friction
        configure_servo(
            model, axes.actuator[r], axes.dof[r], g, fr.K_c_Nm, fr.K_v_Nm_s_per_rad, timestep_s
        )
        gains.append(g)
    peak = model.actuator_forcerange[axes.actuator, 1].copy()
    return ServoModel(model, axes, tuple(gains), peak)


def robot_servo_model(robot: RobotModel, q0: np.ndarray, settings: ForwardSettings, h: float):
    """The servo model of one robot alone (prefix "")."""
    root = load_kr210(robot.params.payload, robot.params.balancer)
    return build_servo_model(
        root.to_xml_string(), root.get_assets(), [("", robot, q0)], settings.servo, h
    )


def check_stability(
    robot: RobotModel,
    plan: ProgramPlan,
    ref: ProgramReference,
    gains: ServoGains,
    h: float,
    name: str = "",
) -> float:
    """Largest spectral radius of the discrete servo loop over poses of the reference.

    Raises ParameterError (naming the robot and ``servo``) if the loop is unstable
    (radius >= 1) at any of them.
    """
    rows = np.unique(np.linspace(0, len(ref.piece) - 1, STABILITY_POSES).astype(int))
    try:
        return loop_radius(robot, plan, gains, h, ref.motion.q[rows], ref.piece[rows])
    except ParameterError as exc:
        who = f"robot {name}: " if name else ""
        raise ParameterError(f"{who}servo: {exc}") from None


def check_servo(
    robot: RobotModel, plan: ProgramPlan, servo: ServoParams, dt_s: float
) -> ServoGains:
    """The servo gains of ``robot`` for ``plan``, checked stable at the program's poses.

    A check before any run (scenario building): every pose the program holds or
    reaches, with the load it carries there, at the physics step ``dt_s``.
    Returns the gains; raises ParameterError if the loop is unstable.
    """
    gains = servo_gains(np.diag(mass_matrix(robot.model, plan.home_pose)), servo)
    poses = np.array([plan.home_pose] + [seg.pose for seg in plan.segments])
    pieces = np.array([0] + [seg.payload for seg in plan.segments])
    loop_radius(robot, plan, gains, dt_s, poses, pieces)
    return gains


def loop_radius(
    robot: RobotModel,
    plan: ProgramPlan,
    gains: ServoGains,
    h: float,
    poses: np.ndarray,
    pieces: np.ndarray,
) -> float:
    """Largest spectral radius of the discrete loop at ``poses`` (K, 6) with loads ``pieces``.

    Raises ParameterError if it is >= 1 (the message names the step and the pose).
    """
    worst, at = 0.0, poses[0]
    for k in np.unique(pieces):
        model = robot.dynamics_with(robot.payload(plan, int(k))).model
        data = mujoco.MjData(model)
        sel = np.flatnonzero(pieces == k)
        M = np.array([mass_matrix(model, poses[j], data) for j in sel])
        rho = loop_spectral_radius(M, gains, robot.params.friction.K_v_Nm_s_per_rad, h)
        j = int(np.argmax(rho))
        if rho[j] > worst:
            worst, at = float(rho[j]), poses[sel[j]]
    if worst >= 1.0:
        raise ParameterError(
            f"the discrete position loop is unstable at the physics step {h:g} s (spectral "
            f"radius {worst:.4f} >= 1 at the pose {np.degrees(at).round(1).tolist()} deg); "
            "lower dt_s or servo.bandwidth_hz"
        )
    return worst


def run_program_forward(
    robot: RobotModel,
    program: ProgramSpec,
    dt_s: float = 1e-3,
    hold_until_s: float | None = None,
    home_override: float | None = None,
    settings: ForwardSettings | None = None,
) -> RobotResult:
    """:func:`~energy_sim.robot.pipeline.run_program` with the arm simulated forward.

    The program is planned once. The physics step is h = T/⌈T/dt_s⌉ over the
    run's length T (the program, or up to ``hold_until_s``), so the grid ends
    exactly at T. The drive chain uses the average currents of the inverse-mode
    run of the same plan (Meike (22)/(33): the fans follow the reference run),
    so that the two modes and the two loops compare like with like. Returns the
    run with its ``tracking``.
    """
    settings = ForwardSettings() if settings is None else settings
    p = robot.plan(program, home_override)
    inverse = run_program(
        robot, program, mechanics=program_mechanics(robot, program, dt_s, hold_until_s, plan=p)
    )
    T = p.duration_s if hold_until_s is None else float(hold_until_s)
    t, h = grid(T, dt_s)
    N = len(t) - 1
    ref = program_reference(robot, p, t)
    q0 = ref.motion.q[0]
    sm = robot_servo_model(robot, q0, settings, h)
    gains = sm.gains[0]
    check_stability(robot, p, ref, gains, h)
    ctrl = np.zeros((N + 1, sm.model.nu))
    ctrl[:, sm.axes.actuator[0]] = servo_ctrl(ref.tau_ff, ref.motion.q, ref.v, gains, robot.gear)
    brakes = program_brakes(robot, p, ref.motion, h)
    events = payload_events(robot, p, ref.piece)
    drive, avg = robot.params.drive, inverse.trace.avg
    # the drive coupled every step (coupled, chunked) records into one bank
    bank = RecordingBank([drive], h, N, avg=[avg]) if settings.loop != "recorded" else None
    if settings.loop == "coupled":
        loop = ForwardLoop(
            sm.model,
            sm.axes,
            ctrl,
            q0[None],
            hook=bank,
            gamma_br=brakes.gamma_br[:, None],
            events=events,
        )
        rec = loop.run()
    elif settings.loop == "chunked":
        rec = rollout_record(
            sm.model,
            sm.axes,
            ctrl,
            q0[None],
            events=events,
            chunk_steps=CHUNK_STEPS,
            on_chunk=bank.chunk_hook(brakes.gamma_br[:, None]),
        )
    else:
        rec = rollout_record(sm.model, sm.axes, ctrl, q0[None], events=events)
    trace = None if bank is None else bank.traces()[0]
    motion = ref.motion._replace(q=rec.q[:, 0], qd=rec.qd[:, 0], qdd=rec.qdd[:, 0])
    loads = applied_loads(robot, p, ref.piece, motion, rec.tau_m[:, 0])
    stages = StageRecords(motion, loads, MotorLoads(rec.tau_m[:, 0], rec.omega_m[:, 0]), brakes)
    run = robot_run(
        robot, p, stages, trace, dt_s=h, avg=avg, dynamics="forward", q_ref=ref.motion.q
    )
    tracking = tracking_report(
        motion.q,
        ref.motion.q,
        rec.tau_m[:N, 0],
        sm.peak_Nm[0],
        h,
        ref.tau_inverse[:N],
        ref.motion.APPL_RUN[:N],
        run.ledger.E_ac_J,
        inverse.ledger.E_ac_J,
        settings,
    )
    return dataclasses.replace(run, tracking=tracking)


def applied_loads(
    robot: RobotModel, plan: ProgramPlan, piece: np.ndarray, motion: Motion, tau_m: np.ndarray
) -> JointLoads:
    """The joint loads of a forward run: the applied motor torque τ_m (N, 6) split up.

    τ_g at the poses followed, f of Meike (7) at the speeds followed, and τ_I the
    rest, G·τ_m − τ_g − f, so that Meike (5a) gives back the applied τ_m.
    """
    tau_g = robot.gravity_pieces(plan, piece, motion.q)
    f = robot.params.friction.torque(motion.qd)
    return JointLoads(robot.gear * tau_m - tau_g - f, tau_g, f)
