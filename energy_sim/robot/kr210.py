"""The KR 210-class robot: parameters, Meike weight balancer, payload, MJCF loading.

``mjcf/kr210/kr210.xml`` holds the arm (KR 210 R2700-2 kinematics, URDF-K link
inertials, armature and motor force ranges); ``mjcf/kr210/README.md`` derives
every number. This module adds what the scenario decides:

* the **payload** (spot-welding gun or gripper) as a body ``tool`` at the
  flange, with mass, centre of mass and inertia from :class:`PayloadParams`;
* the **A2 weight balancer** of Meike Fig. 2 as a spatial tendon with a linear
  spring between a site on link 1 and a site on link 2, placed and tuned from
  :class:`BalancerParams` so that MuJoCo's passive force is exactly Meike
  (8)-(10). MuJoCo then computes D(q)q̈ + C(q, q̇)q̇ + g(q) + e(q) of Meike (4):
  ``mj_inverse`` returns M·q̈ + bias − qfrc_passive, and qfrc_passive[A2] = −e₂.

Both can be applied to a dm_control ``mjcf.RootElement`` (before compiling) or
to a compiled ``mujoco.MjModel`` (in place, for sweeps without recompiling).
Sign convention: e(q) is a load torque like g(q), i.e. the torque the drive
must supply to hold the balancer, Meike (10).

dm_control is imported lazily: importing this module does not import it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import mujoco
import numpy as np

from energy_sim.checks import (
    SCHEMA_CONFIG,
    Limit,
    check_inertia,
    check_limits,
    check_positive,
    check_vector,
    inertia_matrix,
    positive,
)
from energy_sim.dynamics.friction import FrictionParams
from energy_sim.exceptions import ModelError, ParameterError
from energy_sim.motion.trajectory import AxisLimits
from energy_sim.paths import mjcf_path

if TYPE_CHECKING:
    from dm_control import mjcf

JOINT_NAMES = ("A1", "A2", "A3", "A4", "A5", "A6")

#: Public total mass of the robot (base + six links) [kg]: sum of the kroshu
#: KR 210 R2700-2 URDF masses, docs/kr210_parameters.md §2a (URDF-K/DER).
KR210_TOTAL_MASS_KG = 1077.4
#: Nominal reach of the wrist centre from the A1 axis [m] (model name "R2700"),
#: docs/kr210_parameters.md §3 (DS/DER).
KR210_REACH_M = 2.70
#: KUKA HOME position {A1 0, A2 -90°, A3 +90°, A4 0, A5 0, A6 0}: upper arm
#: vertical, forearm horizontal. Same joint zero and signs as the ROS-I URDFs
#: (docs/kr210_parameters.md §1a).
KR210_HOME_RAD = (0.0, -math.pi / 2, math.pi / 2, 0.0, 0.0, 0.0)

#: Joint ranges [deg], docs/kr210_parameters.md §8 row "Range" (URDF-K, KR 210 R2700-2).
KR210_RANGE_DEG = (
    (-185.0, 185.0),
    (-140.0, -5.0),
    (-120.0, 168.0),
    (-350.0, 350.0),
    (-125.0, 125.0),
    (-350.0, 350.0),
)
#: The same in rad, converted once.
KR210_RANGE_RAD = tuple((math.radians(lo), math.radians(hi)) for lo, hi in KR210_RANGE_DEG)
#: Axis speed limits [deg/s], docs/kr210_parameters.md §1b, KR 210 R2700 extra row
#: (DS via URDF: KUKA "Spez KR QUANTEC extra"); the same speeds give the §4a
#: gear ratios. The kroshu R2700-2 values (116.8, 111.4, 112, 179, 172, 220)
#: differ by < 5 %.
KR210_V_MAX_DEG_S = (123.0, 115.0, 112.0, 179.0, 172.0, 219.0)

# Names of the MJCF elements this module edits (kr210.xml, README).
BASE_BODY = "base"
FLANGE_BODY = "link_6"
ATTACHMENT_SITE = "attachment_site"
TOOL_BODY = "tool"
BALANCER_TENDON = "balancer"
BALANCER_PIVOT_SITE = "balancer_pivot"  # point A of Meike Fig. 2, on link 1
BALANCER_CRANK_SITE = "balancer_crank"  # point B of Meike Fig. 2, on link 2
#: A2 axis position in the link_1 body frame [m] (docs/kr210_parameters.md §8, A2 origin).
A2_IN_LINK1_M = (0.330, 0.0, 0.0)
#: Direction O→A of the balancer pivot in the A2 plane (x, z of link 1): behind
#: and slightly below A2, from the commented-out balancer of kuka_experimental
#: kr210r2700extra_macro.xacro, pivot (-0.80, -0.067) from A2 (§6, URDF low).
#: It does not change the torque (only d, r, q2_bal0 do); it places the drawing.
BALANCER_PIVOT_DIR = (-0.80 / math.hypot(0.80, 0.067), -0.067 / math.hypot(0.80, 0.067))
#: Lateral (A2-axis) offset of the balancer plane [m]: beside the upper arm,
#: which sits at y ≈ -0.12 (link_2 CoM, §2a). Any common value of both sites
#: leaves Meike (8)-(10) unchanged. Estimate.
BALANCER_PLANE_Y_M = 0.30


#: v_max from §1b (DS via URDF, see KR210_V_MAX_DEG_S); a_max and j_max are
#: docs/kr210_parameters.md §8 **GUESS** values (no public source).
KR210_LIMITS = AxisLimits(
    v_max=tuple(math.radians(v) for v in KR210_V_MAX_DEG_S),  # [rad/s]
    a_max=(3.0, 3.0, 3.5, 6.0, 6.0, 8.0),  # [rad/s²]
    j_max=(20.0, 20.0, 25.0, 60.0, 60.0, 80.0),  # [rad/s³]
)


#: Joint-side friction of Meike (7), docs/kr210_parameters.md §8 **GUESS** (~1.5-2 % of
#: τ_max for K_c; no identified KR 210 friction is public).
KR210_FRICTION_KC_NM = (150.0, 150.0, 120.0, 40.0, 30.0, 15.0)
KR210_FRICTION_KV_NM_S_PER_RAD = (300.0, 300.0, 200.0, 40.0, 30.0, 10.0)
#: The same as the default friction of a robot.
KR210_FRICTION = FrictionParams(KR210_FRICTION_KC_NM, KR210_FRICTION_KV_NM_S_PER_RAD)


class AxisDrivetrain(NamedTuple):
    """Gear and motor numbers that enter the MJCF (armature, force range)."""

    gear_ratio: tuple[float, ...]  # G_i of Meike (5), motor rad per joint rad
    rotor_inertia_kg_m2: tuple[float, ...]  # motor rotor incl. brake
    joint_torque_max_Nm: tuple[float, ...]  # permissible joint torque
    gear_efficiency: tuple[float, ...]  # η_i, only used to size the motor peak torque

    def armature_kg_m2(self) -> np.ndarray:
        """Rotor inertia seen at the joint, J_rotor·G² [kg m²] (part of D(q), Meike (4))."""
        return np.asarray(self.rotor_inertia_kg_m2) * np.asarray(self.gear_ratio) ** 2

    def motor_peak_torque_Nm(self) -> np.ndarray:
        """Motor peak torque τ_max/(G·η) [N m] (docs/kr210_parameters.md §8, DER)."""
        g, eta = np.asarray(self.gear_ratio), np.asarray(self.gear_efficiency)
        return np.asarray(self.joint_torque_max_Nm) / (g * eta)

    def joint_torque_capability_Nm(self) -> np.ndarray:
        """Joint torque the motor peak delivers through the gear, η·G·τ_peak [N m]."""
        g, eta = np.asarray(self.gear_ratio), np.asarray(self.gear_efficiency)
        return eta * g * self.motor_peak_torque_Nm()


#: docs/kr210_parameters.md §8. Gear ratios DER/GUESS (§4a, KR 120 R3900 machine-data
#: motor speeds over the §1b axis speeds); rotor inertias and efficiencies
#: GUESS; joint torque limits URDF-K (kroshu R2700-2 "effort", §3).
KR210_DRIVETRAIN = AxisDrivetrain(
    gear_ratio=(219.0, 235.0, 247.0, 200.0, 199.0, 156.0),
    rotor_inertia_kg_m2=(4.0e-3, 4.0e-3, 3.0e-3, 8.0e-4, 8.0e-4, 4.0e-4),
    joint_torque_max_Nm=(7290.0, 8910.0, 6988.84717, 2274.29199, 1398.30298, 781.554626),
    gear_efficiency=(0.85, 0.85, 0.85, 0.80, 0.80, 0.80),
)


@dataclass(frozen=True)
class PayloadParams:
    """Tool at the flange (spot-welding gun or gripper + part).

    Frame: the KUKA $FLANGE frame at the flange centre (site
    ``attachment_site``), z pointing out of the flange.

    Defaults: Meike's validation load of 154 kg (Sec. II-A-3, Fig. 3). Its
    centre of mass 240 mm out of the flange is the KR 210 rated-load distance
    Lz, docs/kr210_parameters.md §8 (**GUESS**). The inertia is an **estimate**: a
    uniform 0.50 × 0.30 × 0.48 m box flush with the flange (its centre at the
    CoM), see :meth:`uniform_box`.
    """

    __pydantic_config__ = SCHEMA_CONFIG

    #: (docs/limits.md): up to ~10x the rated 210 kg; CoM within 5 m of the flange
    LIMITS: ClassVar[dict[str, Limit]] = {
        "mass_kg": Limit(1e-3, 2000.0, "kg"),
        "com_m": Limit(-5.0, 5.0, "m"),
        "inertia_kg_m2": Limit(-1e4, 1e4, "kg m^2"),
    }

    mass_kg: float = 154.0
    #: centre of mass in the flange frame [m]
    com_m: tuple[float, float, float] = (0.0, 0.0, 0.24)
    #: inertia about the CoM in flange axes [kg m²]: (Ixx, Iyy, Izz) or, full,
    #: (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) in MuJoCo's ``fullinertia`` order
    inertia_kg_m2: tuple[float, ...] = (4.1118, 6.16513, 4.36333)

    def __post_init__(self) -> None:
        check_limits(self)
        object.__setattr__(self, "com_m", check_vector("com_m", self.com_m, 3, "m"))
        object.__setattr__(
            self, "inertia_kg_m2", check_inertia("inertia_kg_m2", self.inertia_kg_m2)
        )

    def inertia_matrix(self) -> np.ndarray:
        """3×3 inertia about the CoM in flange axes [kg m²]."""
        return inertia_matrix(self.inertia_kg_m2)

    @classmethod
    def uniform_box(
        cls, mass_kg: float, size_m: tuple[float, float, float] = (0.50, 0.30, 0.48)
    ) -> PayloadParams:
        """Uniform box flush with the flange: CoM at z = size_z/2, inertia m/12·(b²+c²)."""
        a, b, c = check_vector("size_m", size_m, 3, "m")
        for name, v in (("size_m[0]", a), ("size_m[1]", b), ("size_m[2]", c)):
            check_positive(name, v, "m")
        m = check_positive("mass_kg", mass_kg, "kg")
        inertia = (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)
        return cls(mass_kg=m, com_m=(0.0, 0.0, c / 2), inertia_kg_m2=inertia)

    def box_size_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Full edge lengths (3,) and axes (3×3, columns) of the uniform box with this inertia.

        Used to draw the tool; clamped to ≥ 2 cm per edge.
        """
        moments, axes = np.linalg.eigh(self.inertia_matrix())
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1.0
        total = moments.sum()
        edges = np.sqrt(np.maximum(6.0 * (total - 2.0 * moments) / self.mass_kg, 4e-4))
        return edges, axes


#: Meike's validation load (default of PayloadParams), 154 kg.
PAYLOAD_VALIDATION = PayloadParams()
#: Rated payload, 210 kg (DS), same box geometry as the default (estimate).
PAYLOAD_RATED = PayloadParams.uniform_box(210.0)


@dataclass(frozen=True)
class BalancerParams:
    """Spring weight balancer of axis 2, Meike Sec. II-A-2 and Fig. 2.

    A (pivot) is fixed on link 1 at distance d from the A2 axis O, B (crank)
    on link 2 at distance r. At q2 = q2_bal0 (full backstroke) B lies on OA and
    the spring has its shortest length l0 = d − r and force f0.

    Defaults (DER, ``scripts/derive_kr210_params.py``, README "Balancer"): d, r
    from the balancer drawn in kuka_experimental kr210r2700extra_macro.xacro
    (docs/kr210_parameters.md §6, URDF low): pivot 0.80 m behind and 0.067 m below
    A2, crank 0.20 m. q2_bal0 is the A2 angle at which the stretched arm
    without payload has zero gravity torque; k_sp and f0 are the least-squares
    fit of −e(q2) to that arm's A2 gravity torque over the A2 range, so the
    balancer carries the arm's own weight and the drive carries the payload.
    """

    __pydantic_config__ = SCHEMA_CONFIG

    #: (docs/limits.md): a balancer within the robot's size, forces up to 10 MN
    LIMITS: ClassVar[dict[str, Limit]] = {
        "d_m": Limit(1e-3, 10.0, "m"),
        "r_m": Limit(1e-3, 10.0, "m"),
        "q2_bal0_rad": Limit(-2 * math.pi, 2 * math.pi, "rad"),
        "k_sp_N_per_m": positive(1e8, "N/m"),
        "f0_N": Limit(0.0, 1e7, "N"),
    }

    d_m: float = 0.803  # |OA| [m]
    r_m: float = 0.200  # |OB| [m]
    q2_bal0_rad: float = -1.4732  # A2 angle of full backstroke [rad] (-84.41°)
    k_sp_N_per_m: float = 26400.0  # spring constant, Meike (9) [N/m]
    f0_N: float = 15900.0  # spring force at q2 = q2_bal0, Meike (9) [N]

    def __post_init__(self) -> None:
        check_limits(self)
        if not self.r_m < self.d_m:
            raise ParameterError(
                f"r_m = {self.r_m!r} m: must be < d_m = {self.d_m!r} m (l0 = d - r)"
            )
        if self.springlength_m == -1.0:
            raise ParameterError(
                f"f0_N = {self.f0_N!r} N: gives a tendon springlength of exactly -1 m, which "
                "MuJoCo reads as 'length at qpos0'; change f0_N slightly"
            )

    @property
    def l0_m(self) -> float:
        """Base spring length l0 = d − r [m], Meike (8)."""
        return self.d_m - self.r_m

    @property
    def springlength_m(self) -> float:
        """MuJoCo tendon rest length l0 − f0/k: then k·(l − rest) = Meike (9) [m]."""
        return self.l0_m - self.f0_N / self.k_sp_N_per_m


#: The balancer of the bundled model (BalancerParams defaults).
KR210_BALANCER = BalancerParams()


def balancer_length(q2: np.ndarray | float, p: BalancerParams) -> np.ndarray:
    """Spring length l_f [m], Meike (8), with θ = q2_bal0 − q2."""
    theta = p.q2_bal0_rad - np.asarray(q2, dtype=float)
    return np.sqrt((p.l0_m + p.r_m * (1.0 - np.cos(theta))) ** 2 + (p.r_m * np.sin(theta)) ** 2)


def balancer_force(q2: np.ndarray | float, p: BalancerParams) -> np.ndarray:
    """Spring force modulus f_sp [N], Meike (9)."""
    return p.k_sp_N_per_m * (balancer_length(q2, p) - p.l0_m) + p.f0_N  # Meike (9)


def balancer_torque(q2: np.ndarray | float, p: BalancerParams) -> np.ndarray:
    """Balancer load torque e₂ = τ_b,2 on A2 [N m], Meike (10).

    e(q) enters Meike (4) like g(q): the drive supplies τ = … + g + e. MuJoCo's
    passive force is its negative, ``qfrc_passive[A2] = −e₂``.
    """
    theta = p.q2_bal0_rad - np.asarray(q2, dtype=float)
    return -balancer_force(q2, p) * p.d_m * p.r_m * np.sin(theta) / balancer_length(q2, p)


def balancer_site_positions(p: BalancerParams) -> tuple[np.ndarray, np.ndarray]:
    """Pivot A in the link_1 frame and crank B in the link_2 frame (origin on A2) [m].

    B is placed so that R_y(q2_bal0)·B lies on the ray O→A: then
    |A − B|² = d² + r² − 2dr·cos(q2 − q2_bal0), which is Meike (8).
    """
    ux, uz = BALANCER_PIVOT_DIR
    ox, oy, oz = A2_IN_LINK1_M
    pivot = np.array([ox + p.d_m * ux, oy + BALANCER_PLANE_Y_M, oz + p.d_m * uz])
    # Rotation about +y by φ maps (x, z) to (x cosφ + z sinφ, −x sinφ + z cosφ);
    # B = r·R_y(−q2_bal0)·u so that R_y(q2_bal0)·B = r·u.
    c, s = math.cos(-p.q2_bal0_rad), math.sin(-p.q2_bal0_rad)
    crank = np.array([p.r_m * (ux * c + uz * s), BALANCER_PLANE_Y_M, p.r_m * (-ux * s + uz * c)])
    return pivot, crank


class AxisIndices(NamedTuple):
    """Addresses of A1..A6 of one robot in a compiled model. Each shape (6,)."""

    qpos: np.ndarray
    dof: np.ndarray
    actuator: np.ndarray


def axis_indices(model: mujoco.MjModel, prefix: str = "") -> AxisIndices:
    """qpos, dof and actuator addresses of joints ``prefix + A1..A6``."""
    qpos, dof, act = [], [], []
    for name in JOINT_NAMES:
        jid = _id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + name)
        qpos.append(model.jnt_qposadr[jid])
        dof.append(model.jnt_dofadr[jid])
        act.append(_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + name))
    return AxisIndices(np.array(qpos), np.array(dof), np.array(act))


def load_kr210(
    payload: PayloadParams | None = PAYLOAD_VALIDATION,
    balancer: BalancerParams | None = KR210_BALANCER,
    *,
    name: str = "kr210",
) -> mjcf.RootElement:
    """``mjcf/kr210/kr210.xml`` as a dm_control element with payload and balancer.

    ``payload=None`` leaves the flange bare; ``balancer=None`` removes the
    tendon and its sites (a robot without weight balancing).
    """
    mjcf = import_mjcf()
    root = mjcf.from_path(str(mjcf_path("kr210", "kr210.xml")))
    root.model = name
    apply_balancer(root, balancer)
    if payload is not None:
        apply_payload(root, payload)
    return root


def import_mjcf():  # returns the dm_control.mjcf module
    """``dm_control.mjcf``, imported without GLFW's "DISPLAY missing" warning.

    dm_control imports its GLFW renderer on import; on a machine without a
    screen that only warns, and energy_sim never renders through it.
    """
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*DISPLAY environment variable is missing")
        from dm_control import mjcf
    return mjcf


def build_kr210_model(
    payload: PayloadParams | None = PAYLOAD_VALIDATION,
    balancer: BalancerParams | None = KR210_BALANCER,
) -> mujoco.MjModel:
    """Compiled robot alone (no floor): :func:`load_kr210` then compile."""
    return compile_mjcf(load_kr210(payload, balancer))


def compile_mjcf(root: mjcf.RootElement) -> mujoco.MjModel:
    """Compile a dm_control element; a compile error becomes :class:`ModelError`."""
    try:
        return mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    except ValueError as exc:
        text = str(exc).strip()
        first = text.splitlines()[0] if text else "compile error"
        raise ModelError(f"model {root.model!r} does not compile: {first}") from None


def apply_payload(
    target: mjcf.RootElement | mujoco.MjModel, payload: PayloadParams, prefix: str = ""
) -> None:
    """Put ``payload`` on the flange.

    * dm_control element: (re)creates body ``tool`` at ``attachment_site`` with
      the inertial and a box drawn from it, excluded from contact with link 5.
    * compiled model: overwrites mass, CoM and inertia of the existing body
      ``prefix + "tool"`` (the model must have been built with a payload) and
      calls ``mj_setConst``.
    """
    if isinstance(target, mujoco.MjModel):
        _payload_in_model(target, payload, prefix)
        return
    site = target.find("site", ATTACHMENT_SITE)
    flange = target.find("body", FLANGE_BODY)
    if site is None or flange is None:
        raise ModelError(
            f"model {target.model!r}: needs body {FLANGE_BODY!r} and site "
            f"{ATTACHMENT_SITE!r} (see mjcf/kr210/kr210.xml)"
        )
    old = target.find("body", TOOL_BODY)
    if old is not None:
        old.remove()
    for exclude in target.contact.get_children("exclude"):
        if exclude.name == "link_5_tool":
            exclude.remove()
    tool = flange.add("body", name=TOOL_BODY, pos=site.pos, quat=site.quat)
    inertia = payload.inertia_kg_m2
    key = "diaginertia" if len(inertia) == 3 else "fullinertia"
    tool.add("inertial", pos=payload.com_m, mass=payload.mass_kg, **{key: inertia})
    edges, axes = payload.box_size_m()
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.flatten())
    tool.add(
        "geom",
        name="tool",
        type="box",
        size=edges / 2,
        pos=payload.com_m,
        quat=quat,
        rgba=(0.35, 0.35, 0.38, 1.0),
        mass=0,
    )
    tool.add("site", name="tool_com", pos=payload.com_m, size=(0.02,), group=4)
    target.contact.add("exclude", name="link_5_tool", body1="link_5", body2=TOOL_BODY)


def apply_balancer(
    target: mjcf.RootElement | mujoco.MjModel, balancer: BalancerParams | None, prefix: str = ""
) -> None:
    """Place the balancer sites and set the tendon spring from ``balancer``.

    Tendon stiffness k_sp and rest length l0 − f0/k_sp make the tendon tension
    Meike (9). ``None`` removes tendon and sites (dm_control element only).
    """
    if isinstance(target, mujoco.MjModel):
        if balancer is None:
            raise ModelError(
                "apply_balancer(None) needs a dm_control element, not a compiled model"
            )
        pivot, crank = balancer_site_positions(balancer)
        sp = _id(target, mujoco.mjtObj.mjOBJ_SITE, prefix + BALANCER_PIVOT_SITE)
        sc = _id(target, mujoco.mjtObj.mjOBJ_SITE, prefix + BALANCER_CRANK_SITE)
        tid = _id(target, mujoco.mjtObj.mjOBJ_TENDON, prefix + BALANCER_TENDON)
        target.site_pos[sp] = pivot
        target.site_pos[sc] = crank
        target.tendon_stiffness[tid] = balancer.k_sp_N_per_m
        target.tendon_lengthspring[tid] = balancer.springlength_m
        mujoco.mj_setConst(target, mujoco.MjData(target))  # tendon_length0 etc.
        return
    tendon = target.find("tendon", BALANCER_TENDON)
    sites = [target.find("site", n) for n in (BALANCER_PIVOT_SITE, BALANCER_CRANK_SITE)]
    if tendon is None or None in sites:
        raise ModelError(
            f"model {target.model!r}: needs tendon {BALANCER_TENDON!r} and sites "
            f"{BALANCER_PIVOT_SITE!r}, {BALANCER_CRANK_SITE!r}"
        )
    if balancer is None:
        tendon.remove()
        for site in sites:
            site.remove()
        return
    pivot, crank = balancer_site_positions(balancer)
    sites[0].pos, sites[1].pos = pivot, crank
    arm = target.find("geom", "balancer_crank_arm")  # drawing of the crank
    if arm is not None:
        arm.fromto = np.concatenate([[0.0, BALANCER_PLANE_Y_M, 0.0], crank])
    tendon.stiffness = balancer.k_sp_N_per_m
    tendon.springlength = (balancer.springlength_m,)
    tendon.damping = 0.0  # no velocity-dependent passive force (β² identity)


def _payload_in_model(model: mujoco.MjModel, payload: PayloadParams, prefix: str) -> None:
    bid = _id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + TOOL_BODY)
    moments, axes = np.linalg.eigh(payload.inertia_matrix())
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1.0
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.flatten())
    model.body_mass[bid] = payload.mass_kg
    model.body_ipos[bid] = payload.com_m
    model.body_iquat[bid] = quat
    model.body_inertia[bid] = moments
    # mass-derived constants (subtree masses, invweights) are cached in the model
    mujoco.mj_setConst(model, mujoco.MjData(model))


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        label = str(kind).split("_")[-1].lower()
        raise ModelError(f"model has no {label} {name!r}")
    return i
