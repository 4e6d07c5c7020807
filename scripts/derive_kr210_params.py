"""Derive the numbers of mjcf/kr210/kr210.xml and its balancer from the source data.

Run ``python scripts/derive_kr210_params.py``; it prints the tables that
``mjcf/kr210/README.md`` quotes:

1. link inertials: the kroshu KR 210 R2700-2 URDF inertials (URDF-K,
   docs/kr210_parameters.md §2a), given in kroshu's DH-style link frames, moved into
   the MJCF body frames (ROS-I convention: every body frame parallel to the
   world at the zero pose, joint axes −z, +y, +y, −x, +y, −x);
2. armature J_rotor·G² and motor force range τ_max/(G·η) per axis (§8);
3. the A2 balancer: q2_bal0, then k_sp and f0 by a linear least-squares fit
   of the balancer torque to the A2 gravity torque of the stretched arm
   without payload (Meike (8)-(10)), and the share it carries;
4. the static A2/A3 torque margins over a pose grid with the rated payload.

Tests import this file (``tests/test_kr210.py``) to check that the XML and
the Python defaults still equal what it derives.
"""

from __future__ import annotations

import dataclasses
import math
import sys

import mujoco
import numpy as np

from energy_sim.robot.kr210 import (
    KR210_BALANCER,
    KR210_DRIVETRAIN,
    KR210_RANGE_RAD,
    PAYLOAD_RATED,
    BalancerParams,
    axis_indices,
    balancer_length,
    balancer_site_positions,
    build_kr210_model,
)

LINKS = ("base", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6")

# kroshu/kuka_robot_descriptions kuka_quantec_support/urdf/kr210_r2700_2_macro.xacro
# @3d082de0 (docs/kr210_parameters.md §2a, URDF-K): joint origins (xyz, rpy), child
# link frame relative to the parent link frame, every joint axis local +z.
KROSHU_JOINTS = (
    ((0.0, 0.0, 0.0), (-math.pi, 0.0, 0.0)),
    ((0.33, 0.0, -0.645), (math.pi / 2, 0.0, 0.0)),
    ((1.15, 0.0, 0.0), (0.0, 0.0, -math.pi / 2)),
    ((0.115, 0.0, 0.0), (math.pi / 2, 0.0, 0.0)),
    ((0.0, 0.0, -1.22), (-math.pi / 2, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (math.pi / 2, 0.0, 0.0)),
)
# Same file: mass [kg], inertial origin xyz [m] and rpy [rad] in the link
# frame, principal moments (ixx, iyy, izz) [kg m²] (the file's off-diagonals are 0).
KROSHU_INERTIALS = {
    "base": (
        225.96,
        (-0.0594893, 0.0021560000000000004, 0.2032507),
        (-0.050860639732366764, -0.0019879300180215415, 1.5231488382154512),
        (12.8309, 9.012, 14.2959),
    ),
    "link_1": (
        363.07,
        (0.0287871760266615, 0.011875249400942, -0.23402828104773202),
        (1.8661968490595335, 0.10258164628689437, -0.21632411420056308),
        (13.2088588047575, 31.4949853249961, 33.8838908182464),
    ),
    "link_2": (
        232.06,
        (0.486870981642679, -0.00190295613203482, -0.11763677497199),
        (-2.820395530490072, -1.218114484700482, 1.2776348095029473),
        (57.7957098112911, 5.63272995683345, 58.559845591006),
    ),
    "link_3": (
        190.33,
        (0.17377229023275398, -0.07596253874848949, 0.136185412704251),
        (2.182263605188562, -0.06560775132626494, -0.05349640342552061),
        (3.46995402943128, 21.1713007283949, 22.2067749058774),
    ),
    "link_4": (
        42.411794929,
        (-7.5764465140740704e-6, 0.0192023882938968, -0.197888748752496),
        (1.5711454552070345, -1.4368320268822927, -1.5712071247684845),
        (0.161324366141546, 1.3645139545175, 1.39158127634524),
    ),
    "link_5": (
        16.991732133,
        (0.062235569792816796, 3.0314811620972e-4, -0.0657532427101687),
        (1.5704759351872302, -0.8762558401259876, -0.0022796281329216955),
        (0.200111908543801, 0.120553626775201, 0.220956494925724),
    ),
    "link_6": (
        6.6,
        (0.0, 0.0, -0.006500000000000001),
        (0.0, 0.0, 0.0),
        (0.0114565, 0.0114565, 0.014535),
    ),
}
# MJCF body origins in the world at the zero pose [m] (docs/kr210_parameters.md §8
# joint origins: A1 (0,0,0.645) on the base, A2 +(0.33,0,0), A3 +(1.15,0,0),
# A4 +(1.22,0,0.115) = wrist centre, A5 +0, A6 +(0.215,0,0) = flange).
BODY_ORIGINS = {
    "base": (0.0, 0.0, 0.0),
    "link_1": (0.0, 0.0, 0.645),
    "link_2": (0.33, 0.0, 0.645),
    "link_3": (1.48, 0.0, 0.645),
    "link_4": (2.70, 0.0, 0.76),
    "link_5": (2.70, 0.0, 0.76),
    "link_6": (2.915, 0.0, 0.76),
}


def rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF rpy (fixed axes x, then y, then z): R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def kroshu_frames(q: np.ndarray | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World pose (R, p) of every kroshu link frame at joint angles q (6,) [rad], default 0.

    Forward kinematics of the kroshu URDF chain itself (joint i turns link i
    about its local +z), independent of the MJCF.
    """
    q = np.zeros(6) if q is None else np.asarray(q, dtype=float)
    frames = {"base": (np.eye(3), np.zeros(3))}
    rot, pos = np.eye(3), np.zeros(3)
    for link, (xyz, rpy), qi in zip(LINKS[1:], KROSHU_JOINTS, q, strict=True):
        pos = pos + rot @ np.asarray(xyz)
        rot = rot @ rpy_matrix(rpy) @ rpy_matrix((0.0, 0.0, qi))
        frames[link] = (rot, pos)
    return frames


def kroshu_com_and_inertia(q: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World CoM (3,) and world inertia tensor (3×3) of every link at q, from the URDF."""
    out = {}
    for link, (rot, pos) in kroshu_frames(q).items():
        _, com, rpy, diag = KROSHU_INERTIALS[link]
        r_in = rot @ rpy_matrix(rpy)
        out[link] = (pos + rot @ np.asarray(com), r_in @ np.diag(diag) @ r_in.T)
    return out


def link_inertials() -> dict[str, tuple[float, np.ndarray, np.ndarray, np.ndarray]]:
    """(mass, pos (3,), quat wxyz (4,), diaginertia (3,)) in each MJCF body frame."""
    out = {}
    frames = kroshu_frames()
    for link in LINKS:
        mass, com, rpy, diag = KROSHU_INERTIALS[link]
        rot, origin = frames[link]
        pos = origin + rot @ np.asarray(com) - np.asarray(BODY_ORIGINS[link])
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, (rot @ rpy_matrix(rpy)).flatten())
        if quat[0] < 0:
            quat = -quat
        out[link] = (mass, pos, quat, np.asarray(diag))
    return out


def joint_axes_world() -> list[np.ndarray]:
    """Axis of each kroshu joint (local z) in the world at the zero pose."""
    frames = kroshu_frames()
    return [frames[link][0][:, 2] for link in LINKS[1:]]


def drive_table() -> dict[str, np.ndarray]:
    d = KR210_DRIVETRAIN
    return {
        "gear": np.asarray(d.gear_ratio),
        "rotor": np.asarray(d.rotor_inertia_kg_m2),
        "armature": d.armature_kg_m2(),
        "tau_max": np.asarray(d.joint_torque_max_Nm),
        "eta": np.asarray(d.gear_efficiency),
        "motor_peak": d.motor_peak_torque_Nm(),
    }


def static_torque(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """τ_g = g(q) + e(q) of Meike (4) for poses q (N, 6): mj_inverse at q̇ = q̈ = 0.

    Constraints (joint limits at the range ends, self-contacts of the coarse
    geoms in folded poses) are switched off while evaluating: they would add
    constraint forces to qfrc_inverse that are not joint loads.
    """
    q = np.atleast_2d(q)
    data = mujoco.MjData(model)
    idx = axis_indices(model)
    out = np.empty((len(q), 6))
    flags = model.opt.disableflags
    model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    try:
        for k, qk in enumerate(q):
            data.qpos[idx.qpos] = qk
            data.qvel[:] = 0.0
            data.qacc[:] = 0.0
            mujoco.mj_inverse(model, data)
            out[k] = data.qfrc_inverse[idx.dof]
    finally:
        model.opt.disableflags = flags
    return out


def a2_grid(n: int = 271) -> np.ndarray:
    lo, hi = KR210_RANGE_RAD[1]
    return np.linspace(lo, hi, n)


def stretched(q2: np.ndarray) -> np.ndarray:
    """Poses with A3 = 0 (forearm in line with the upper arm), others 0."""
    q = np.zeros((len(q2), 6))
    q[:, 1] = q2
    return q


def size_balancer(template: BalancerParams = KR210_BALANCER) -> dict[str, float]:
    """q2_bal0, k_sp and f0 for the template's d and r (Meike (8)-(10)).

    q2_bal0: the A2 angle at which the stretched arm without payload has zero
    A2 gravity torque. k_sp, f0: least squares of g₂(q2) + e₂(q2) = 0 over the
    A2 range for that arm; e₂ is linear in (k_sp, f0):
    e₂ = −[k_sp·(l_f − l0) + f0]·d·r·sinθ/l_f.
    """
    bare = build_kr210_model(payload=None, balancer=None)
    q2 = a2_grid()
    g2 = static_torque(bare, stretched(q2))[:, 1]
    # zero crossing of the gravity torque (linear interpolation, then refine)
    k = int(np.flatnonzero(np.diff(np.sign(g2)))[0])
    lo, hi = q2[k], q2[k + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        gm = static_torque(bare, stretched(np.array([mid])))[0, 1]
        if np.sign(gm) == np.sign(g2[k]):
            lo = mid
        else:
            hi = mid
    q2_bal0 = 0.5 * (lo + hi)
    geom = dataclasses.replace(template, q2_bal0_rad=q2_bal0)
    theta = q2_bal0 - q2
    lf = balancer_length(q2, geom)
    lever = geom.d_m * geom.r_m * np.sin(theta) / lf
    a = np.column_stack([-(lf - geom.l0_m) * lever, -lever])  # e₂ = a @ (k, f0)
    (k_sp, f0), *_ = np.linalg.lstsq(a, -g2, rcond=None)
    return {"q2_bal0_rad": q2_bal0, "k_sp_N_per_m": float(k_sp), "f0_N": float(f0)}


def pose_grid(n2: int = 28, n3: int = 30) -> np.ndarray:
    """Static-torque pose grid: A2 × A3 over their ranges, A5 ∈ {−125°, −90°, 0, 90°, 125°},
    A4 ∈ {0, 90°}; A1 and A6 do not change gravity torques (A6 only via the payload CoM,
    which is on the A6 axis)."""
    q2 = np.linspace(*KR210_RANGE_RAD[1], n2)
    q3 = np.linspace(*KR210_RANGE_RAD[2], n3)
    q4 = np.radians([0.0, 90.0])
    q5 = np.radians([-125.0, -90.0, 0.0, 90.0, 125.0])
    g = np.stack(np.meshgrid(q2, q3, q4, q5, indexing="ij"), axis=-1).reshape(-1, 4)
    q = np.zeros((len(g), 6))
    q[:, 1:5] = g
    return q


def gravity_margins(model: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Worst margin 1 − |τ_g|/τ_cap per axis (6,) and the |τ_g| max (6,) over poses q."""
    tau = np.abs(static_torque(model, q))
    cap = KR210_DRIVETRAIN.joint_torque_capability_Nm()
    worst = tau.max(axis=0)
    return 1.0 - worst / cap, worst


def main() -> int:
    np.set_printoptions(precision=6, suppress=True)
    print("## Link inertials in the MJCF body frames (from kroshu R2700-2, URDF-K)\n")
    print("| body | mass [kg] | pos [m] | quat (w x y z) | diaginertia [kg m²] |")
    print("|---|---|---|---|---|")
    for link, (mass, pos, quat, diag) in link_inertials().items():
        print(f"| {link} | {mass:.6g} | {_fmt(pos)} | {_fmt(quat, 10)} | {_fmt(diag)} |")
    print("\nXML lines:")
    for link, (mass, pos, quat, diag) in link_inertials().items():
        print(
            f'  {link}: <inertial mass="{mass:.10g}" pos="{_fmt(pos)}" quat="{_fmt(quat, 10)}" '
            f'diaginertia="{_fmt(diag)}"/>'
        )
    total = sum(v[0] for v in KROSHU_INERTIALS.values())
    print(f"\ntotal mass {total:.2f} kg; joint axes in the world at zero pose:")
    for i, axis in enumerate(joint_axes_world(), start=1):
        print(f"  A{i}: {np.round(axis, 12) + 0.0}")

    print("\n## Armature and motor force range (docs/kr210_parameters.md §8)\n")
    t = drive_table()
    print(
        "| axis | G | J_rotor [kg m²] | armature J·G² [kg m²] | τ_max [N m] | η | "
        "motor peak τ_max/(G·η) [N m] | G·peak [N m] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for i in range(6):
        print(
            f"| A{i + 1} | {t['gear'][i]:g} | {t['rotor'][i]:g} | {t['armature'][i]:.6g} | "
            f"{t['tau_max'][i]:g} | {t['eta'][i]:g} | {t['motor_peak'][i]:.6g} | "
            f"{t['gear'][i] * t['motor_peak'][i]:.6g} |"
        )

    print("\n## A2 balancer sizing (Meike (8)-(10))\n")
    fit = size_balancer()
    p = KR210_BALANCER
    print(f"d = {p.d_m} m, r = {p.r_m} m (xacro hint, §6); l0 = d - r = {p.l0_m:.4f} m")
    q2_fit = fit["q2_bal0_rad"]
    print(
        f"fit: q2_bal0 = {q2_fit:.6f} rad ({math.degrees(q2_fit):.3f} deg), "
        f"k_sp = {fit['k_sp_N_per_m']:.1f} N/m, f0 = {fit['f0_N']:.1f} N"
    )
    print(
        f"model defaults: q2_bal0 = {p.q2_bal0_rad} rad, k_sp = {p.k_sp_N_per_m} N/m, "
        f"f0 = {p.f0_N} N, springlength = {p.springlength_m:.10g} m"
    )
    pivot, crank = balancer_site_positions(p)
    print(
        f'XML: <site name="balancer_pivot" pos="{_fmt(pivot, 10)}"/>, '
        f'<site name="balancer_crank" pos="{_fmt(crank, 10)}"/>, '
        f'stiffness="{p.k_sp_N_per_m:.10g}" springlength="{p.springlength_m:.10g}"'
    )
    q2 = a2_grid(28)
    bare = build_kr210_model(payload=None, balancer=None)
    rated = build_kr210_model(payload=PAYLOAD_RATED, balancer=None)
    from energy_sim.robot.kr210 import balancer_force, balancer_torque

    e2 = balancer_torque(q2, p)
    g_arm = static_torque(bare, stretched(q2))[:, 1]
    g_rated = static_torque(rated, stretched(q2))[:, 1]
    print(
        "\n| A2 [deg] | l_f [m] | f_sp [kN] | e₂ [kN m] | g₂ arm [kN m] | g₂ arm+210 kg [kN m] |"
        " share of arm+210 kg [%] |"
    )
    print("|---|---|---|---|---|---|---|")
    for i in range(0, len(q2), 3):
        share = -e2[i] / g_rated[i] * 100 if abs(g_rated[i]) > 50 else float("nan")
        print(
            f"| {math.degrees(q2[i]):.1f} | {balancer_length(q2[i], p):.4f} | "
            f"{balancer_force(q2[i], p) / 1e3:.2f} | {e2[i] / 1e3:.3f} | {g_arm[i] / 1e3:.3f} | "
            f"{g_rated[i] / 1e3:.3f} | {share:.0f} |"
        )

    print("\n## Static torque margins, 210 kg payload, pose grid (A2 x A3 x A4 x A5)\n")
    q = pose_grid()
    cap = KR210_DRIVETRAIN.joint_torque_capability_Nm()
    for label, bal in (("with balancer", p), ("without balancer", None)):
        m = build_kr210_model(payload=PAYLOAD_RATED, balancer=bal)
        margin, worst = gravity_margins(m, q)
        print(
            f"{label}: max |τ_g| A2 = {worst[1]:.0f} N m, A3 = {worst[2]:.0f} N m "
            f"(capability {cap[1]:.0f}, {cap[2]:.0f}); margin A2 {margin[1] * 100:.1f} %, "
            f"A3 {margin[2] * 100:.1f} %"
        )
    return 0


def _fmt(v: np.ndarray, digits: int = 9) -> str:
    return " ".join(f"{x:.{digits}g}" if abs(x) > 1e-13 else "0" for x in v)


if __name__ == "__main__":
    sys.exit(main())
