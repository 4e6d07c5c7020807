"""Joint servo control for the forward simulation: gains, the MuJoCo actuator, stability.

Each joint i is driven by its motor through a MuJoCo ``general`` actuator with
an affine bias (gain 1, bias 0 − kp_m·ℓ − kd_m·ℓ̇, ℓ = G·q the actuator length):

    τ_m = ctrl − kp_m·G·q − kd_m·G·q̇         [N·m at the motor shaft],
    joint torque G·τ_m = G·ctrl − kp·q − kd·q̇  with kp = G²·kp_m, kd = G²·kd_m,

clamped to the actuator's ``forcerange`` — the motor peak torque τ_max/(G·η) of
the MJCF, so saturation is at the motor-and-gear limit. With

    ctrl = (τ_ff + kp·q_ref + kd·q̇_ref)/G

the joint torque is τ_ff + kp·(q_ref − q) + kd·(q̇_ref − q̇): model feed-forward
(inverse dynamics of the reference, Meike (4) + friction (7)) plus PD feedback,
computed inside ``mj_step`` (also under ``mujoco.rollout``), with no Python in
the loop. Gains per joint from the inertia it drives and a stated bandwidth:
kp = J_eff·ω_c², kd = 2ζ·J_eff·ω_c, ω_c = 2π·f_c (docs/forward.md).

The integrator is MuJoCo's semi-implicit Euler with explicit damping
(``mjDSBL_EULERDAMP``): the actuator force MuJoCo reports for a step is the one
it applied, and the feed-forward of :mod:`energy_sim.dynamics.forward` is the
exact discrete inverse of that step. Friction acts in the mechanics (joint
``damping`` = K_v, ``frictionloss`` = K_c, Meike (7)), so the motors overcome it
and the actuator torque is Meike (5a)'s τ_m = (τ + f)/G. :func:`loop_spectral_radius`
checks the discrete closed loop at the time step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from energy_sim.checks import SCHEMA_CONFIG, Limit, check_range
from energy_sim.exceptions import ModelError, ParameterError

#: Largest physics step of a forward simulation [s]: the drive chain samples at
#: the physics step, and 5 ms already blurs the bus ripple of a 1 kHz trace.
MAX_TIMESTEP_S = 0.005


@dataclass(frozen=True)
class ServoParams:
    """The position loop of every joint: bandwidth f_c [Hz] and damping ratio ζ.

    Defaults are estimates: 10 Hz lies below the first gear/structure resonance of
    a 200 kg-class arm (roughly 15-25 Hz, so the loop cannot be made much stiffer)
    and well above the content of the jerk-limited reference (the feed-forward
    carries the motion; the feedback only corrects); ζ = 1 (critical damping)
    gives no overshoot at the process points.
    """

    __pydantic_config__ = SCHEMA_CONFIG
    LIMITS: ClassVar[dict[str, Limit]] = {
        "bandwidth_hz": Limit(0.1, 100.0, "Hz"),
        "damping_ratio": Limit(0.1, 5.0),
    }

    bandwidth_hz: float = 10.0
    damping_ratio: float = 1.0

    def __post_init__(self) -> None:
        check_range("bandwidth_hz", self.bandwidth_hz, 0.1, 100.0, "Hz")
        check_range("damping_ratio", self.damping_ratio, 0.1, 5.0)

    @property
    def omega_c_rad_s(self) -> float:
        """ω_c = 2π·f_c [rad/s]."""
        return 2.0 * math.pi * self.bandwidth_hz


#: The default servo loop (10 Hz, critically damped).
DEFAULT_SERVO = ServoParams()


class ServoGains(NamedTuple):
    """Joint-side PD gains per joint, shapes (n,)."""

    kp_Nm_per_rad: np.ndarray  #: kp = J_eff·ω_c²
    kd_Nm_s_per_rad: np.ndarray  #: kd = 2ζ·J_eff·ω_c


def servo_gains(J_eff_kg_m2: ArrayLike, params: ServoParams) -> ServoGains:
    """kp = J·ω_c², kd = 2ζ·J·ω_c for the joint inertias ``J_eff_kg_m2`` (n,) [kg m²]."""
    J = np.asarray(J_eff_kg_m2, dtype=float)
    if J.ndim != 1 or not np.all(np.isfinite(J) & (J > 0)):
        raise ParameterError(f"J_eff_kg_m2 = {J.tolist()!r}: every inertia must be > 0")
    w = params.omega_c_rad_s
    return ServoGains(J * w * w, 2.0 * params.damping_ratio * J * w)


def mass_matrix(model: mujoco.MjModel, qpos: ArrayLike, data: mujoco.MjData | None = None):
    """Joint-space inertia M(q) (nv, nv) [kg m², armature included] at ``qpos`` (nq,)."""
    d = mujoco.MjData(model) if data is None else data
    d.qpos[:] = qpos
    mujoco.mj_fwdPosition(model, d)  # kinematics, composite inertia, M
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, d, M)
    return M


def configure_servo(
    model: mujoco.MjModel,
    actuators: ArrayLike,
    dofs: ArrayLike,
    gains: ServoGains,
    K_c_Nm: ArrayLike,
    K_v_Nm_s_per_rad: ArrayLike,
    timestep_s: float,
) -> None:
    """Turn the ``motor`` actuators of joints ``dofs`` into servos, in place.

    ``actuators``, ``dofs`` (n,) pair each actuator with the dof it drives (joint
    transmission, gear G = ``actuator_gear[:, 0]``); ``gains`` joint-side; friction
    K_c, K_v (n,) of Meike (7) become the dofs' ``frictionloss`` and ``damping``.
    Sets the physics step, the Euler integrator with explicit damping, and
    switches contacts off (robots of a cell do not touch; contact is not modelled).
    The actuators keep their force range (the motor peak torque).
    """
    act = np.asarray(actuators, dtype=int)
    dof = np.asarray(dofs, dtype=int)
    kp, kd = (np.asarray(g, dtype=float) for g in gains)
    Kc, Kv = np.asarray(K_c_Nm, dtype=float), np.asarray(K_v_Nm_s_per_rad, dtype=float)
    if not (act.shape == dof.shape == kp.shape == kd.shape == Kc.shape == Kv.shape):
        raise ParameterError(
            f"actuators, dofs, gains, friction: need equal shapes, got {act.shape}, "
            f"{dof.shape}, {kp.shape}, {kd.shape}, {Kc.shape}, {Kv.shape}"
        )
    if not (math.isfinite(timestep_s) and 0 < timestep_s <= MAX_TIMESTEP_S):
        raise ParameterError(
            f"timestep_s = {timestep_s!r} s: the physics step must be in (0, {MAX_TIMESTEP_S:g}]"
        )
    joint = mujoco.mjtTrn.mjTRN_JOINT
    for a, d in zip(act, dof, strict=True):
        if model.actuator_trntype[a] != joint or model.jnt_dofadr[model.actuator_trnid[a, 0]] != d:
            raise ModelError(f"actuator {model.actuator(a).name!r} does not drive dof {d}")
        if not model.actuator_forcelimited[a]:
            raise ModelError(
                f"actuator {model.actuator(a).name!r}: needs a forcerange (the motor peak torque)"
            )
    G = model.actuator_gear[act, 0]
    model.actuator_gaintype[act] = mujoco.mjtGain.mjGAIN_FIXED
    model.actuator_biastype[act] = mujoco.mjtBias.mjBIAS_AFFINE
    model.actuator_dyntype[act] = mujoco.mjtDyn.mjDYN_NONE
    model.actuator_gainprm[act] = 0.0
    model.actuator_gainprm[act, 0] = 1.0
    model.actuator_biasprm[act] = 0.0
    model.actuator_biasprm[act, 1] = -kp / G**2  # per unit of actuator length G·q
    model.actuator_biasprm[act, 2] = -kd / G**2
    model.actuator_ctrllimited[act] = 0  # ctrl carries kp·q_ref: not a torque
    model.dof_damping[dof] = Kv  # Meike (7), viscous
    model.dof_frictionloss[dof] = Kc  # Meike (7), Coulomb (with stiction at rest)
    # the sharpest Coulomb friction MuJoCo integrates stably: time constant 2 steps
    model.dof_solref[dof, 0] = 2.0 * timestep_s
    model.dof_solref[dof, 1] = 1.0
    model.opt.timestep = timestep_s
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP) | int(
        mujoco.mjtDisableBit.mjDSBL_CONTACT
    )


def servo_ctrl(
    tau_ff_Nm: np.ndarray, q_ref: np.ndarray, qd_ref: np.ndarray, gains: ServoGains, gear
) -> np.ndarray:
    """ctrl = (τ_ff + kp·q_ref + kd·q̇_ref)/G, shapes (N, n) [N·m at the motor shaft]."""
    kp, kd = gains
    return (tau_ff_Nm + kp * q_ref + kd * qd_ref) / np.asarray(gear, dtype=float)


def loop_spectral_radius(
    M: np.ndarray, gains: ServoGains, K_v_Nm_s_per_rad: ArrayLike, timestep_s: float
) -> np.ndarray:
    """Spectral radius of the discrete closed loop of the tracking error at inertias ``M``.

    ``M`` (K, n, n): joint-space inertia at K poses. Error e = q − q_ref, ė: the
    semi-implicit Euler step with explicit PD and viscous friction,
    ė⁺ = ė + h·M⁻¹(−kp·e − (kd + K_v)·ė), e⁺ = e + h·ė⁺. The loop is stable when
    every value (K,) is < 1. Coulomb friction and gravity changes are left out
    (the linearisation about the reference).
    """
    M = np.atleast_3d(np.asarray(M, dtype=float))
    if M.ndim == 2:
        M = M[None]
    kp, kd = (np.asarray(g, dtype=float) for g in gains)
    n = kp.shape[0]
    h = float(timestep_s)
    Kp, D = np.diag(kp), np.diag(kd + np.asarray(K_v_Nm_s_per_rad, dtype=float))
    eye = np.eye(n)
    out = np.empty(len(M))
    for k, Mk in enumerate(M):
        Minv = np.linalg.inv(Mk)
        dv_e, dv_v = -h * Minv @ Kp, eye - h * Minv @ D  # ė⁺ = dv_e·e + dv_v·ė
        A = np.block([[eye + h * dv_e, h * dv_v], [dv_e, dv_v]])
        out[k] = np.max(np.abs(np.linalg.eigvals(A)))
    return out
