"""energy_sim.robot and energy_sim.paths: parameters, Meike (8)-(10), payload and balancer."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pydantic
import pytest
from conftest import assert_close

from energy_sim.exceptions import ModelError, ParameterError
from energy_sim.paths import mjcf_dir, mjcf_path
from energy_sim.robot.kr210 import (
    KR210_BALANCER,
    KR210_LIMITS,
    KR210_RANGE_DEG,
    PAYLOAD_RATED,
    PAYLOAD_VALIDATION,
    BalancerParams,
    PayloadParams,
    apply_balancer,
    apply_payload,
    axis_indices,
    balancer_force,
    balancer_length,
    balancer_torque,
    build_kr210_model,
    compile_mjcf,
    load_kr210,
)

DATA_FILE = Path(__file__).resolve().parent.parent / "docs" / "kr210_parameters.md"
OTHER_BALANCER = BalancerParams(
    d_m=0.65, r_m=0.25, q2_bal0_rad=-1.30, k_sp_N_per_m=52000.0, f0_N=4000.0
)


def inverse(model: mujoco.MjModel, q, qd, qdd) -> np.ndarray:
    """qfrc_inverse without constraints (random poses may self-touch or sit on a limit)."""
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse.copy()


# --- paths -------------------------------------------------------------------------------


def test_mjcf_paths_find_the_model_files_and_name_missing_ones():
    assert (mjcf_dir() / "kr210" / "kr210.xml").is_file()
    assert mjcf_path("kr210", "scene.xml").name == "scene.xml"
    with pytest.raises(ModelError, match=r"kr210[/\\]nope\.xml: MJCF file not found"):
        mjcf_path("kr210", "nope.xml")


# --- Meike (8)-(10) as functions ------------------------------------------------------------


@pytest.mark.parametrize("p", [KR210_BALANCER, OTHER_BALANCER], ids=["default", "other"])
def test_balancer_torque_is_the_derivative_of_the_spring_energy(p):
    """e₂ = dV/dq2 with V = ½k(l−l0)² + f0(l−l0): Meike (10) is the conservative spring torque."""
    q2 = np.linspace(-2.4, -0.1, 41)
    h = 1e-6

    def energy(q):
        stretch = balancer_length(q, p) - p.l0_m
        return 0.5 * p.k_sp_N_per_m * stretch**2 + p.f0_N * stretch

    numeric = (energy(q2 + h) - energy(q2 - h)) / (2 * h)
    assert_close(balancer_torque(q2, p), numeric, rtol=1e-6, atol=1e-5, what="e2 vs dV/dq2")
    # law of cosines form of Meike (8)
    cosines = np.sqrt(p.d_m**2 + p.r_m**2 - 2 * p.d_m * p.r_m * np.cos(q2 - p.q2_bal0_rad))
    assert_close(balancer_length(q2, p), cosines, rtol=1e-14, what="l_f")


def test_balancer_at_full_backstroke_has_base_length_preload_and_no_torque():
    p = KR210_BALANCER
    assert balancer_length(p.q2_bal0_rad, p) == pytest.approx(p.l0_m, abs=1e-15)
    assert balancer_force(p.q2_bal0_rad, p) == pytest.approx(p.f0_N, abs=1e-9)
    assert balancer_torque(p.q2_bal0_rad, p) == pytest.approx(0.0, abs=1e-9)
    # it pulls the arm back towards q2_bal0 from both sides: e₂ has the sign of q2 − q2_bal0
    assert balancer_torque(p.q2_bal0_rad + 0.5, p) > 0 > balancer_torque(p.q2_bal0_rad - 0.5, p)


def test_springlength_gives_meike_9_as_a_linear_spring():
    p = KR210_BALANCER
    q2 = np.linspace(-2.4, -0.1, 11)
    assert_close(
        p.k_sp_N_per_m * (balancer_length(q2, p) - p.springlength_m),
        balancer_force(q2, p),
        rtol=1e-13,
        what="f_sp",
    )


# --- parameter validation ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass_kg": -3.0}, r"^mass_kg = -3.0 kg: must be in \[0.001, 2000\]"),
        ({"com_m": (0.0, 0.1)}, r"^com_m = \(0.0, 0.1\): must be 3 finite numbers"),
        ({"inertia_kg_m2": (1.0, 1.0)}, r"^inertia_kg_m2 = \(1.0, 1.0\): must be 3 \(diagonal\)"),
        ({"inertia_kg_m2": (1.0, 1.0, 3.0)}, r"^inertia_kg_m2 = .*triangle inequality"),
        ({"inertia_kg_m2": (1.0, 1.0, 1.0, 2.0, 0.0, 0.0)}, r"^inertia_kg_m2 = .*must be > 0"),
    ],
)
def test_payload_rejects_bad_values_naming_the_field(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        PayloadParams(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"d_m": 0.0}, r"^d_m = 0.0 m: must be in \[0.001, 10\]"),
        ({"r_m": 0.9}, r"^r_m = 0.9 m: must be < d_m"),
        ({"k_sp_N_per_m": -1.0}, r"^k_sp_N_per_m = -1.0 N/m: must be > 0"),
        ({"f0_N": -5.0}, r"^f0_N = -5.0 N: must be in \[0, 1e7\]"),
        ({"q2_bal0_rad": math.nan}, r"^q2_bal0_rad = nan rad: must be in \[-6.28319, 6.28319\]"),
        # l0 − f0/k = −1 exactly is MuJoCo's "length at qpos0" sentinel
        ({"d_m": 0.8, "r_m": 0.3, "k_sp_N_per_m": 1000.0, "f0_N": 1500.0}, r"^f0_N = .*-1"),
    ],
)
def test_balancer_rejects_bad_values_naming_the_field(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        BalancerParams(**kwargs)


def test_parameter_types_load_as_strict_scenario_sections():
    payload = pydantic.TypeAdapter(PayloadParams).validate_python(
        {"mass_kg": 100.0, "com_m": [0.0, 0.0, 0.2], "inertia_kg_m2": [2.0, 2.0, 1.0]}
    )
    assert payload.com_m == (0.0, 0.0, 0.2) and isinstance(payload.inertia_kg_m2, tuple)
    with pytest.raises(pydantic.ValidationError):
        pydantic.TypeAdapter(BalancerParams).validate_python({"k_sp": 1.0})
    with pytest.raises(pydantic.ValidationError, match="mass_kg = -1"):
        pydantic.TypeAdapter(PayloadParams).validate_python({"mass_kg": -1})


def test_payload_defaults_are_the_documented_box_estimate():
    box = PayloadParams.uniform_box(154.0)
    assert PAYLOAD_VALIDATION.mass_kg == 154.0  # Meike Fig. 3 validation load
    assert PAYLOAD_VALIDATION.com_m == (0.0, 0.0, 0.24)  # §8 Lz = 240 mm (GUESS)
    assert_close(PAYLOAD_VALIDATION.inertia_kg_m2, box.inertia_kg_m2, rtol=2e-6, what="inertia")
    assert PAYLOAD_RATED.mass_kg == 210.0 and PAYLOAD_RATED.com_m == (0.0, 0.0, 0.24)
    edges, _ = PAYLOAD_VALIDATION.box_size_m()
    assert_close(np.sort(edges), [0.30, 0.48, 0.50], rtol=1e-5, what="drawn box")


# --- limits against the data file --------------------------------------------------------


def test_axis_limits_are_the_data_file_values():
    # docs/kr210_parameters.md §1b (KR 210 R2700 extra, DS via URDF) and §8 (a, jerk: GUESS)
    assert_close(
        np.degrees(KR210_LIMITS.v_max), [123, 115, 112, 179, 172, 219], rtol=1e-12, what="v_max"
    )
    assert KR210_LIMITS.a_max == (3.0, 3.0, 3.5, 6.0, 6.0, 8.0)
    assert KR210_LIMITS.j_max == (20.0, 20.0, 25.0, 60.0, 60.0, 80.0)
    assert KR210_RANGE_DEG == (
        (-185, 185),
        (-140, -5),
        (-120, 168),
        (-350, 350),
        (-125, 125),
        (-350, 350),
    )


def test_axis_limits_match_the_parameter_document():
    text = DATA_FILE.read_text(encoding="utf-8").replace("−", "-")

    def row(start: str) -> list[str]:
        line = next(ln for ln in text.splitlines() if ln.startswith(start))
        return [c.strip() for c in line.strip("|").split("|")]

    speeds = row("| KR 210 R2700 extra | ±185")[7]
    assert [float(v) for v in speeds.split(",")] == list(
        np.round(np.degrees(KR210_LIMITS.v_max), 9)
    )
    assert [float(v) for v in row("| a_max |")[1:7]] == list(KR210_LIMITS.a_max)
    assert [float(v) for v in row("| jerk_max |")[1:7]] == list(KR210_LIMITS.j_max)
    ranges = row("| Range |")[1:7]
    for cell, (lo, hi) in zip(ranges, KR210_RANGE_DEG, strict=True):
        nums = [float(v) for v in re.findall(r"[-+]?\d+", cell.replace("±", ""))]
        expected = [-nums[0], nums[0]] if cell.startswith("±") else nums
        assert expected == [lo, hi], cell


# --- applying payload and balancer -------------------------------------------------------


def random_states(n: int, seed: int = 1) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    lo, hi = np.array(KR210_RANGE_DEG).T
    return [
        (np.radians(rng.uniform(lo, hi)), rng.normal(0, 1, 6), rng.normal(0, 2, 6))
        for _ in range(n)
    ]


def test_payload_and_balancer_set_in_a_compiled_model_equal_a_recompiled_one():
    full = PayloadParams(
        mass_kg=120.0, com_m=(0.05, -0.02, 0.3), inertia_kg_m2=(4.0, 5.0, 3.0, 0.3, -0.2, 0.1)
    )
    reference = build_kr210_model(payload=full, balancer=OTHER_BALANCER)
    model = build_kr210_model()  # 154 kg, default balancer
    apply_payload(model, full)
    apply_balancer(model, OTHER_BALANCER)
    for q, qd, qdd in random_states(5):
        assert_close(
            inverse(model, q, qd, qdd),
            inverse(reference, q, qd, qdd),
            rtol=1e-10,
            atol=1e-8,
            what="qfrc_inverse",
        )


def test_full_payload_inertia_is_used_as_given():
    """A rotated diagonal inertia given as full tensor acts like the same body turned."""
    full = PayloadParams(
        mass_kg=80.0, com_m=(0.0, 0.0, 0.2), inertia_kg_m2=(3.0, 2.0, 4.0, 0.5, 0.0, 0.0)
    )
    model = build_kr210_model(payload=full)
    data = mujoco.MjData(model)
    data.qpos[:] = np.radians([10, -60, 80, 20, 30, 40])
    mujoco.mj_kinematics(model, data)
    tool = model.body("tool").id
    rot = data.ximat[tool].reshape(3, 3)
    flange = data.site("attachment_site").xmat.reshape(3, 3)
    world = rot @ np.diag(model.body_inertia[tool]) @ rot.T
    assert_close(
        flange.T @ world @ flange,
        full.inertia_matrix(),
        rtol=0,
        atol=1e-12,
        what="tool inertia in flange axes",
    )
    com = data.site("attachment_site").xpos + flange @ np.array(full.com_m)
    assert_close(data.xipos[tool], com, rtol=0, atol=1e-12, what="tool CoM")


def test_apply_payload_twice_replaces_the_tool():
    root = load_kr210(payload=PAYLOAD_VALIDATION)
    apply_payload(root, PAYLOAD_RATED)
    model = compile_mjcf(root)
    assert model.body("tool").mass[0] == 210.0
    assert sum(model.body(i).name == "tool" for i in range(model.nbody)) == 1


def test_missing_elements_raise_model_errors():
    bare = build_kr210_model(payload=None, balancer=None)
    with pytest.raises(ModelError, match="no body 'tool'"):
        apply_payload(bare, PAYLOAD_VALIDATION)
    with pytest.raises(ModelError, match="no site 'balancer_pivot'"):
        apply_balancer(bare, KR210_BALANCER)
    with pytest.raises(ModelError, match="no joint 'r9/A1'"):
        axis_indices(bare, "r9/")


def test_removing_the_balancer_removes_its_torque_only():
    with_b = build_kr210_model()
    without = build_kr210_model(balancer=None)
    assert with_b.ntendon == 1 and without.ntendon == 0
    for q, qd, qdd in random_states(3, seed=7):
        diff = inverse(with_b, q, qd, qdd) - inverse(without, q, qd, qdd)
        expected = np.zeros(6)
        expected[1] = balancer_torque(q[1], KR210_BALANCER)
        assert_close(diff, expected, rtol=1e-9, atol=1e-9, what="balancer part of mj_inverse")


def test_other_balancer_parameters_move_only_sites_and_spring():
    model = build_kr210_model(balancer=dataclasses.replace(KR210_BALANCER, k_sp_N_per_m=1.0e5))
    assert model.tendon_stiffness[0] == 1.0e5
    assert model.tendon_damping[0] == 0.0
