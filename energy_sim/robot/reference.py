"""The servo's reference: one robot's program on the uniform grid of the physics step.

The forward mode (:mod:`energy_sim.robot.forward`) integrates at a fixed step h,
so the program is evaluated at t_k = k·h (:func:`grid`,
:meth:`~energy_sim.motion.program.ProgramPlan.motion_at`). The feed-forward is
the exact inverse of MuJoCo's semi-implicit Euler step (docs/forward.md): the
split inverse dynamics (Meike (4), each piece with the load it carries) plus
friction (7) at the reference positions q_k, the step velocities
(q_k − q_{k−1})/h and the step accelerations (v_{k+1} − v_k)/h. Beside it, the
inverse mode's own torque on the same instants (analytic q̇, q̈), for the
cross-validation, and the model edits at the load changes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from energy_sim.dynamics.forward import ModelEvent
from energy_sim.motion.program import Motion, ProgramPlan
from energy_sim.robot.kr210 import apply_payload
from energy_sim.robot.model import RobotModel


class ProgramReference(NamedTuple):
    """One robot's program on the grid t_k = k·h, k = 0..N (the servo's reference)."""

    motion: Motion  #: the analytic reference at the N + 1 instants (signals, segments)
    v: np.ndarray  #: (N + 1, 6) step velocities (q_k − q_{k−1})/h [rad/s]
    tau_ff: np.ndarray  #: (N + 1, 6) feed-forward joint torque, Meike (4) + (7) [N·m]
    tau_inverse: np.ndarray  #: (N + 1, 6) the inverse mode's motor torque on the grid [N·m]
    piece: np.ndarray  #: (N + 1,) payload index carried at each instant
    hold: np.ndarray  #: (N,) brakes must stay open (moving, process standstill)


def grid(duration_s: float, dt_s: float) -> tuple[np.ndarray, float]:
    """The uniform grid over [0, duration]: instants (N + 1,) and step h <= dt_s [s]."""
    n = max(1, math.ceil(duration_s / dt_s - 1e-9))
    h = duration_s / n
    return h * np.arange(n + 1), h


def program_reference(robot: RobotModel, plan: ProgramPlan, t: np.ndarray) -> ProgramReference:
    """The reference of ``plan`` on the uniform grid ``t`` and its feed-forward."""
    h = float(t[1] - t[0])
    motion = plan.motion_at(t)
    q = motion.q
    v = np.zeros_like(q)
    v[1:] = (q[1:] - q[:-1]) / h  # the robot rests before t = 0
    a = np.zeros_like(q)
    a[:-1] = (v[1:] - v[:-1]) / h  # the step that takes (q_k, v_k) to (q_k+1, v_k+1)
    piece = plan.payload_index(motion.segment)
    tau_ff = joint_torque(robot, plan, piece, q, v, a)
    tau_inverse = joint_torque(robot, plan, piece, q, motion.qd, motion.qdd) / robot.gear  # (5a)
    hold = robot.brake_hold_signal(plan, motion)[:-1]
    return ProgramReference(motion, v, tau_ff, tau_inverse, piece, hold)


def joint_torque(
    robot: RobotModel,
    plan: ProgramPlan,
    piece: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
) -> np.ndarray:
    """τ_I + τ_g + f (N, 6) [N·m] at (q, q̇, q̈), Meike (4) and (7), each with its load.

    Samples at rest (q̇ = q̈ = 0: standstills, the wait at home) need only the
    gravity torque of their pose, computed once per distinct pose and load.
    """
    rest = ~np.any(qd != 0.0, axis=1) & ~np.any(qdd != 0.0, axis=1)
    tau = np.empty_like(q)
    moving = ~rest
    if moving.any():
        split = robot.split_pieces(plan, piece[moving], q[moving], qd[moving], qdd[moving])
        tau[moving] = split.tau_I + split.tau_g + robot.params.friction.torque(qd[moving])
    if rest.any():
        keys = np.column_stack([q[rest], piece[rest]])
        unique, inverse = np.unique(keys, axis=0, return_inverse=True)
        tau_g = robot.gravity_pieces(plan, unique[:, -1].astype(int), unique[:, :-1].copy())
        tau[rest] = tau_g[inverse.ravel()]  # f(0) = 0: Coulomb friction is zero at rest
    return tau


def payload_events(
    robot: RobotModel, plan: ProgramPlan, piece: np.ndarray, prefix: str = ""
) -> dict[int, list[ModelEvent]]:
    """Model edits at the steps where the carried load changes (and step 0, to reset)."""
    changes = np.flatnonzero(piece[1:-1] != piece[:-2]) + 1  # steps 1..N-1
    if len(changes) == 0 and piece[0] == 0:
        return {}
    events: dict[int, list[ModelEvent]] = {}
    for k in (0, *changes.tolist()):
        payload = robot.payload(plan, int(piece[k]))
        events[k] = [lambda m, p=payload: apply_payload(m, p, prefix)]
    return events
