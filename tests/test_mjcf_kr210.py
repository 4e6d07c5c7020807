"""mjcf/kr210: the MuJoCo model is Meike (4) with public KR 210 parameters.

Physics identities first (kinematics and inertials equal the source URDF
chain, balancer = Meike (10), β² scaling), then the acceptance numbers.
"""

from __future__ import annotations

import importlib.util
import math

import mujoco
import numpy as np
import pytest
from conftest import REPO, assert_close, step_and_check_warnings

from energy_sim.robot.kr210 import (
    JOINT_NAMES,
    KR210_BALANCER,
    KR210_DRIVETRAIN,
    KR210_HOME_RAD,
    KR210_LIMITS,
    KR210_RANGE_RAD,
    KR210_REACH_M,
    KR210_TOTAL_MASS_KG,
    PAYLOAD_RATED,
    BalancerParams,
    axis_indices,
    balancer_length,
    balancer_site_positions,
    balancer_torque,
    build_kr210_model,
)

pytestmark = pytest.mark.filterwarnings("ignore:.*DISPLAY environment variable is missing")

KR210_XML = REPO / "mjcf" / "kr210" / "kr210.xml"
SCENE_XML = REPO / "mjcf" / "kr210" / "scene.xml"
OTHER_BALANCER = BalancerParams(
    d_m=0.65, r_m=0.25, q2_bal0_rad=-1.30, k_sp_N_per_m=52000.0, f0_N=4000.0
)


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def derive():
    return load_script("derive_kr210_params")


@pytest.fixture(scope="module")
def xml_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(KR210_XML))


# --- scenes ------------------------------------------------------------------------------


@pytest.mark.parametrize("hold", [True, False], ids=["held", "falling"])
@pytest.mark.parametrize("scene", ["scene.xml", "kr210.xml", "code_154kg", "code_210kg_no_bal"])
def test_every_scene_compiles_and_steps_1s_without_warnings(scene, hold):
    if scene.endswith(".xml"):
        model = mujoco.MjModel.from_xml_path(str(KR210_XML.parent / scene))
    elif scene == "code_154kg":
        model = build_kr210_model()
    else:
        model = build_kr210_model(payload=PAYLOAD_RATED, balancer=None)
    step_and_check_warnings(model, hold)


def test_home_keyframe_and_no_self_collision_at_home():
    scene = mujoco.MjModel.from_xml_path(str(SCENE_XML))  # with floor
    for model in (scene, build_kr210_model(payload=PAYLOAD_RATED)):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        assert_close(data.qpos, KR210_HOME_RAD, rtol=0, atol=1e-9, what="home")
        mujoco.mj_forward(model, data)
        contacts = [
            (model.geom(c.geom1).name, model.geom(c.geom2).name) for c in data.contact[: data.ncon]
        ]
        assert not contacts, f"contacts at home: {contacts}"


def test_names_sites_and_classes_follow_menagerie():
    model = build_kr210_model()
    assert [model.joint(i).name for i in range(model.njnt)] == list(JOINT_NAMES)
    assert [model.actuator(i).name for i in range(model.nu)] == list(JOINT_NAMES)
    for site in ("attachment_site", "tcp", "wrist_centre", "balancer_pivot", "balancer_crank"):
        assert model.site(site).id >= 0
    text = KR210_XML.read_text()
    assert '<compiler angle="radian" autolimits="true"/>' in text
    for i in range(1, 7):
        assert f'<default class="a{i}">' in text


def test_no_damping_friction_or_velocity_dependent_passive_force(xml_model):
    for model in (xml_model, build_kr210_model()):
        assert np.all(model.dof_damping == 0) and np.all(model.dof_frictionloss == 0)
        assert np.all(model.tendon_damping == 0) and np.all(model.tendon_frictionloss == 0)
        assert np.all(model.jnt_stiffness == 0)
        data = mujoco.MjData(model)
        data.qpos[:] = np.radians([10, -70, 60, 5, 20, 30])
        mujoco.mj_forward(model, data)
        at_rest = data.qfrc_passive.copy()
        data.qvel[:] = [1.0, -2.0, 1.5, 3.0, -2.0, 4.0]
        mujoco.mj_forward(model, data)
        assert_close(data.qfrc_passive, at_rest, rtol=0, atol=1e-12, what="passive vs qvel")


# --- kinematics and inertials are the source data ----------------------------------------


def test_bodies_equal_the_kroshu_urdf_chain_at_any_pose(derive):
    """World CoM and inertia of every link equal the URDF's own forward kinematics."""
    model = build_kr210_model(payload=None)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 6)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for link, (com, inertia) in derive.kroshu_com_and_inertia(q).items():
            b = model.body(link).id
            rot = data.ximat[b].reshape(3, 3)
            assert_close(data.xipos[b], com, rtol=0, atol=2e-9, what=f"{link} CoM")
            assert_close(
                rot @ np.diag(model.body_inertia[b]) @ rot.T,
                inertia,
                rtol=0,
                atol=1e-7,
                what=f"{link} inertia",
            )
    axes = [model.jnt_axis[j] for j in range(6)]
    for mine, ref in zip(axes, derive.joint_axes_world(), strict=True):
        assert_close(mine, ref, rtol=0, atol=1e-12, what="joint axis")


def test_xml_drive_numbers_are_the_derived_ones(xml_model, derive):
    table = derive.drive_table()
    assert_close(xml_model.dof_armature, table["armature"], rtol=1e-9, what="armature J*G^2")
    assert_close(xml_model.actuator_gear[:, 0], table["gear"], rtol=0, what="gear")
    for col in (0, 1):
        sign = -1 if col == 0 else 1
        assert_close(
            xml_model.actuator_forcerange[:, col],
            sign * table["motor_peak"],
            rtol=1e-9,
            what="forcerange",
        )
        assert_close(
            xml_model.actuator_ctrlrange[:, col],
            sign * table["motor_peak"],
            rtol=1e-9,
            what="ctrlrange",
        )
    assert np.all(xml_model.actuator_forcelimited) and np.all(xml_model.actuator_ctrllimited)


def test_xml_balancer_is_the_default_balancer_params(xml_model):
    pivot, crank = balancer_site_positions(KR210_BALANCER)
    assert_close(xml_model.site("balancer_pivot").pos, pivot, rtol=0, atol=1e-9, what="pivot")
    assert_close(xml_model.site("balancer_crank").pos, crank, rtol=0, atol=1e-9, what="crank")
    assert xml_model.tendon_stiffness[0] == KR210_BALANCER.k_sp_N_per_m
    assert_close(
        xml_model.tendon_lengthspring[0],
        [KR210_BALANCER.springlength_m] * 2,
        rtol=1e-9,
        what="springlength",
    )


def test_balancer_sizing_script_reproduces_the_defaults(derive):
    fit = derive.size_balancer()
    assert fit["q2_bal0_rad"] == pytest.approx(KR210_BALANCER.q2_bal0_rad, abs=1e-4)
    assert fit["k_sp_N_per_m"] == pytest.approx(KR210_BALANCER.k_sp_N_per_m, rel=0.01)
    assert fit["f0_N"] == pytest.approx(KR210_BALANCER.f0_N, rel=0.01)


# --- Meike (4): balancer and time scaling -------------------------------------------------


@pytest.mark.parametrize("params", [KR210_BALANCER, OTHER_BALANCER], ids=["default", "other"])
def test_tendon_passive_force_is_meike_10_over_the_a2_range(params):
    model = build_kr210_model(balancer=params)
    data = mujoco.MjData(model)
    q2 = np.linspace(*KR210_RANGE_RAD[1], 401)
    passive, length = np.empty_like(q2), np.empty_like(q2)
    rng = np.random.default_rng(5)
    for k, angle in enumerate(q2):
        data.qpos[:] = rng.uniform(-1, 1, 6)  # other joints must not matter
        data.qpos[1] = angle
        mujoco.mj_forward(model, data)
        passive[k], length[k] = data.qfrc_passive[1], data.ten_length[0]
        assert np.all(np.abs(data.qfrc_passive[[0, 2, 3, 4, 5]]) < 1e-9)
    meike = balancer_torque(q2, params)
    assert_close(length, balancer_length(q2, params), rtol=1e-12, what="l_f, Meike (8)")
    scale = np.abs(meike).max()
    assert_close(-passive, meike, rtol=1e-9, atol=1e-9 * scale, what="-qfrc_passive vs (10)")
    big = np.abs(meike) > 1e-3 * scale
    assert np.all(np.abs(-passive[big] / meike[big] - 1) < 1e-9)


def test_mj_inverse_includes_the_balancer():
    model = build_kr210_model()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = home_like(rng)
        data.qpos[:], data.qvel[:], data.qacc[:] = q, 0.0, 0.0
        mujoco.mj_inverse(model, data)
        with_b = data.qfrc_inverse.copy()
        # the same state with the tendon spring switched off
        model.tendon_stiffness[0] = 0.0
        mujoco.mj_inverse(model, data)
        model.tendon_stiffness[0] = KR210_BALANCER.k_sp_N_per_m
        expected = np.zeros(6)
        expected[1] = balancer_torque(q[1], KR210_BALANCER)
        assert_close(
            with_b - data.qfrc_inverse,
            expected,
            rtol=1e-9,
            atol=1e-9,
            what="balancer in mj_inverse",
        )


def home_like(rng: np.random.Generator) -> np.ndarray:
    """Random pose near HOME, away from limits and self-contact."""
    return np.asarray(KR210_HOME_RAD) + np.radians(rng.uniform(-35, 35, 6))


def test_beta_squared_identity_of_inverse_dynamics():
    """τ(β) = β²·(τ_ref − τ_g) + τ_g under q(t) = q_O(βt) (Meike (36)-(37), docs/derivations.md)."""
    model = build_kr210_model(payload=PAYLOAD_RATED)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)

    def tau(q, qd, qdd):
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(model, data)
        assert data.nefc == 0  # no contact or limit constraint at these states
        return data.qfrc_inverse.copy()

    for _ in range(10):
        q, qd, qdd = home_like(rng), rng.normal(0, 1.0, 6), rng.normal(0, 3.0, 6)
        ref, grav = tau(q, qd, qdd), tau(q, 0 * qd, 0 * qdd)
        for beta in (0.08, 0.5, 1.7):
            direct = tau(q, beta * qd, beta**2 * qdd)
            scaled = beta**2 * (ref - grav) + grav
            assert_close(direct, scaled, rtol=1e-9, atol=1e-9 * np.abs(ref).max(), what="β²")


# --- acceptance numbers ----------------------------------------------------------------


def test_mass_is_within_5_percent_of_the_public_total():
    model = build_kr210_model(payload=None)
    robot = model.body_subtreemass[model.body("base").id]
    print(f"\nrobot mass {robot:.1f} kg vs public {KR210_TOTAL_MASS_KG} kg (kroshu R2700-2 sum)")
    assert robot == pytest.approx(KR210_TOTAL_MASS_KG, rel=0.05)
    assert robot == pytest.approx(1070.0, rel=0.05)  # "≈1.07 t" of the brief / §8


def test_reach_of_the_wrist_centre_is_2700_mm():
    """Largest distance of the wrist centre from the A1 axis (A2 = 0 is outside the range
    but defines the reach geometrically: a1 + a2 + √(d4² + a3²))."""
    model = build_kr210_model(payload=None)
    data = mujoco.MjData(model)
    reach = 0.0
    for q3 in np.radians(np.linspace(-20.0, 20.0, 4001)):
        data.qpos[:] = (0.0, 0.0, q3, 0.0, 0.0, 0.0)
        mujoco.mj_kinematics(model, data)
        reach = max(reach, math.hypot(*data.site("wrist_centre").xpos[:2]))
    print(f"\nwrist-centre reach {reach:.4f} m (nominal {KR210_REACH_M} m)")
    assert reach == pytest.approx(0.33 + 1.15 + math.hypot(1.22, 0.115), abs=1e-6)
    assert reach == pytest.approx(KR210_REACH_M, rel=0.01)


def test_joint_ranges_axes_and_speed_limits_are_the_data_file_values(xml_model):
    assert_close(xml_model.jnt_range, np.array(KR210_RANGE_RAD), rtol=1e-9, what="range")
    assert np.all(xml_model.jnt_limited)
    expected_axes = [(0, 0, -1), (0, 1, 0), (0, 1, 0), (-1, 0, 0), (0, 1, 0), (-1, 0, 0)]
    assert_close(xml_model.jnt_axis, expected_axes, rtol=0, what="axes (§1a)")
    v_max = xml_model.numeric("v_max").data
    assert_close(v_max, KR210_LIMITS.v_max, rtol=1e-9, what="custom numeric v_max")


def test_static_gravity_torques_fit_the_drives_only_with_the_balancer(derive):
    """A2/A3 static torque g + e over a pose grid with 210 kg stays within η·G·τ_peak."""
    q = derive.pose_grid()
    cap = KR210_DRIVETRAIN.joint_torque_capability_Nm()
    margin, worst = derive.gravity_margins(build_kr210_model(payload=PAYLOAD_RATED), q)
    bare_margin, bare_worst = derive.gravity_margins(
        build_kr210_model(payload=PAYLOAD_RATED, balancer=None), q
    )
    print(
        f"\n{len(q)} poses, 210 kg: worst margin A2 {margin[1]:.1%} ({worst[1]:.0f} of "
        f"{cap[1]:.0f} N m), A3 {margin[2]:.1%} ({worst[2]:.0f} of {cap[2]:.0f} N m); "
        f"A2 without balancer {bare_margin[1]:.1%} ({bare_worst[1]:.0f} N m)"
    )
    assert margin[1] > 0 and margin[2] > 0
    assert bare_margin[1] < 0  # the balancer is what makes A2 fit
    # the motors' force range covers the same torques (actuator force = torque / G)
    assert np.all(
        worst[1:3] / KR210_DRIVETRAIN.gear_ratio[1:3] < KR210_DRIVETRAIN.motor_peak_torque_Nm()[1:3]
    )


def test_home_pose_holds_within_force_range():
    model = build_kr210_model(payload=PAYLOAD_RATED)
    idx = axis_indices(model)
    data = mujoco.MjData(model)
    data.qpos[idx.qpos] = KR210_HOME_RAD
    mujoco.mj_inverse(model, data)
    ctrl = data.qfrc_inverse[idx.dof] / model.actuator_gear[idx.actuator, 0]
    assert np.all(np.abs(ctrl) < model.actuator_forcerange[idx.actuator, 1])
