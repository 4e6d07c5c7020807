"""energy_sim.cell_model: the four-robot cell composed with dm_control.mjcf."""

from __future__ import annotations

import dataclasses
import importlib.util
from itertools import product

import mujoco
import numpy as np
import pytest
from conftest import REPO, assert_close, step_and_check_warnings

from energy_sim.cell.layout import (
    CELL_ARM_POSES_DEG,
    CELL_CLEARANCE_M,
    DEFAULT_CELL,
    RobotPlacement,
    build_cell_model,
    compose_cell,
    min_robot_distance,
    representative_poses,
)
from energy_sim.exceptions import ParameterError
from energy_sim.robot.kr210 import (
    JOINT_NAMES,
    KR210_HOME_RAD,
    PAYLOAD_RATED,
    BalancerParams,
    PayloadParams,
    axis_indices,
    build_kr210_model,
)

pytestmark = pytest.mark.filterwarnings("ignore:.*DISPLAY environment variable is missing")

#: Distinct payloads and balancers, so that a mix-up between robots shows.
MIXED_CELL = (
    dataclasses.replace(DEFAULT_CELL[0], payload=PayloadParams()),
    dataclasses.replace(DEFAULT_CELL[1], payload=PAYLOAD_RATED),
    dataclasses.replace(DEFAULT_CELL[2], payload=PayloadParams.uniform_box(60.0, (0.3, 0.3, 0.3))),
    dataclasses.replace(
        DEFAULT_CELL[3], payload=None, balancer=BalancerParams(k_sp_N_per_m=20000.0, f0_N=12000.0)
    ),
)


@pytest.fixture(scope="module")
def cell() -> mujoco.MjModel:
    return build_cell_model()


@pytest.fixture(scope="module")
def mixed() -> mujoco.MjModel:
    return build_cell_model(MIXED_CELL)


def test_cell_has_four_prefixed_robots_and_a_home_key(cell):
    assert cell.nq == cell.nv == cell.nu == 24
    for p in DEFAULT_CELL:
        idx = axis_indices(cell, p.prefix)
        assert [cell.actuator(i).name for i in idx.actuator] == [p.prefix + n for n in JOINT_NAMES]
        assert_close(
            cell.key("home").qpos[idx.qpos],
            KR210_HOME_RAD,
            rtol=0,
            atol=1e-12,
            what=f"{p.name} home",
        )
        assert cell.body(f"{p.prefix}tool").mass[0] == 154.0
    assert [cell.key(i).name for i in range(cell.nkey)] == ["home"]
    assert cell.body("car_body").id > 0 and cell.body("skid").id > 0


def test_base_poses_come_from_the_placements(cell):
    data = mujoco.MjData(cell)
    mujoco.mj_resetDataKeyframe(cell, data, cell.key("home").id)
    mujoco.mj_kinematics(cell, data)
    for p in DEFAULT_CELL:
        base = cell.body(f"{p.prefix}base").id
        assert_close(data.xpos[base], p.pos_m, rtol=0, atol=1e-12, what=f"{p.name} base")
        heading = data.xmat[base].reshape(3, 3)[:, 0]  # robot x axis = its forward direction
        assert_close(
            heading,
            [np.cos(p.yaw_rad), np.sin(p.yaw_rad), 0],
            rtol=0,
            atol=1e-12,
            what=f"{p.name} yaw",
        )


@pytest.mark.parametrize("hold", [True, False], ids=["held", "falling"])
def test_cell_steps_1s_without_warnings_and_without_contacts_at_home(cell, hold):
    data = mujoco.MjData(cell)
    mujoco.mj_resetDataKeyframe(cell, data, cell.key("home").id)
    mujoco.mj_forward(cell, data)
    assert data.ncon == 0
    data = step_and_check_warnings(cell, hold, 1.0, key=cell.key("home").id)
    if hold:
        assert_close(data.qpos, cell.key("home").qpos, rtol=0, atol=1e-3, what="held at home")


def test_each_robot_carries_its_own_payload_and_balancer(mixed):
    assert mixed.body("r1/tool").mass[0] == 154.0
    assert mixed.body("r2/tool").mass[0] == 210.0
    assert mixed.body("r3/tool").mass[0] == 60.0
    assert mujoco.mj_name2id(mixed, mujoco.mjtObj.mjOBJ_BODY, "r4/tool") == -1
    assert mixed.tendon_stiffness[mixed.tendon("r4/balancer").id] == 20000.0
    k_default = DEFAULT_CELL[0].balancer.k_sp_N_per_m
    assert mixed.tendon_stiffness[mixed.tendon("r1/balancer").id] == k_default


def test_inverse_dynamics_do_not_depend_on_the_composition(mixed):
    """Robot alone vs the same robot in the cell: equal mj_inverse torques (1e-9 relative)."""
    rng = np.random.default_rng(4)
    data = mujoco.MjData(mixed)
    for p in MIXED_CELL:
        alone = build_kr210_model(p.payload, p.balancer)
        d1 = mujoco.MjData(alone)
        idx = axis_indices(mixed, p.prefix)
        poses = representative_poses(p, n_a1=3)
        for q in poses[rng.choice(len(poses), 4, replace=False)]:
            qd, qdd = rng.normal(0, 1.0, 6), rng.normal(0, 3.0, 6)
            mujoco.mj_resetDataKeyframe(mixed, data, mixed.key("home").id)
            data.qpos[idx.qpos], data.qvel[idx.dof], data.qacc[idx.dof] = q, qd, qdd
            mujoco.mj_inverse(mixed, data)
            assert data.nefc == 0  # no contacts or limits at these states
            d1.qpos[:], d1.qvel[:], d1.qacc[:] = q, qd, qdd
            mujoco.mj_inverse(alone, d1)
            tau = d1.qfrc_inverse
            assert_close(
                data.qfrc_inverse[idx.dof],
                tau,
                rtol=1e-9,
                atol=1e-9 * np.abs(tau).max(),
                what=f"{p.name} τ",
            )


def test_robots_keep_clearance(cell):
    """Links and tools of different robots stay ≥ CELL_CLEARANCE_M apart.

    Checked at HOME and at every representative pose (CELL_ARM_POSES_DEG with
    A1 swept over each robot's working sector), all combinations between
    robots. When the robot programs exist, ADD THEIR POSES HERE (e.g. the
    trajectory samples of every move, or its via points with A1 envelope).
    """
    poses = {p.name: representative_poses(p) for p in DEFAULT_CELL}
    result = min_robot_distance(cell, poses, distmax_m=2.0)
    print(
        f"\nclearance {CELL_CLEARANCE_M} m; closest {result.distance_m:.3f} m between "
        f"{result.geom_a} and {result.geom_b} at A1..A6 "
        f"{np.degrees(result.pose_a).round(1)} / {np.degrees(result.pose_b).round(1)} deg"
    )
    assert result.distance_m >= CELL_CLEARANCE_M
    # no pose touches the floor or the robot itself (others at home)
    data = mujoco.MjData(cell)
    for p in DEFAULT_CELL:
        idx = axis_indices(cell, p.prefix)
        for q in poses[p.name]:
            mujoco.mj_resetDataKeyframe(cell, data, cell.key("home").id)
            data.qpos[idx.qpos] = q
            mujoco.mj_forward(cell, data)
            assert data.ncon == 0, f"{p.name} at {np.degrees(q).round(1)} deg touches something"


def test_distance_query_equals_a_direct_evaluation(cell):
    """The pruned search returns the true minimum over its pose combinations."""
    a, b = DEFAULT_CELL[0], DEFAULT_CELL[2]  # facing each other across the car
    poses = {a.name: representative_poses(a, n_a1=2), b.name: representative_poses(b, n_a1=2)}
    result = min_robot_distance(cell, poses, distmax_m=3.0)
    data = mujoco.MjData(cell)
    groups = {}
    for p in (a, b):
        root = cell.body(f"{p.prefix}").id
        groups[p.name] = [
            g
            for g in range(cell.ngeom)
            if cell.body_rootid[cell.geom_bodyid[g]] == root and cell.geom_contype[g]
        ]
    fromto = np.zeros(6)
    best = np.inf
    for qa, qb in product(poses[a.name], poses[b.name]):
        data.qpos[axis_indices(cell, a.prefix).qpos] = qa
        data.qpos[axis_indices(cell, b.prefix).qpos] = qb
        mujoco.mj_kinematics(cell, data)
        for ga, gb in product(groups[a.name], groups[b.name]):
            best = min(best, mujoco.mj_geomDistance(cell, data, ga, gb, 3.0, fromto))
    assert result.distance_m == pytest.approx(best, abs=1e-9)


def test_distance_query_sees_robots_that_are_too_close():
    """Anti-test: two robots 3.5 m apart, facing each other, collide when stretched."""
    near = (
        RobotPlacement("a", pos_m=(0, 0, 0), yaw_deg=0.0),
        RobotPlacement("b", pos_m=(3.5, 0, 0), yaw_deg=180.0),
    )
    model = build_cell_model(near, with_static_parts=False)
    stretched = np.radians([[0, -20, 20, 0, 0, 0]])
    result = min_robot_distance(model, {"a": stretched, "b": stretched})
    assert result.distance_m < 0.0 < CELL_CLEARANCE_M


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": "r/1"}, r"^name = 'r/1': must start with a letter"),
        ({"name": "r1", "pos_m": (0, 0)}, r"^pos_m = \(0, 0\): must be 3 finite numbers"),
        ({"name": "r1", "a1_sector_deg": (-200, 0)}, r"^a1_sector_deg = \(-200, 0\) deg"),
        (
            {"name": "r1", "yaw_deg": float("inf")},
            r"^yaw_deg = inf deg: must be in \[-3600, 3600\]",
        ),
    ],
)
def test_placement_rejects_bad_values_naming_the_field(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        RobotPlacement(**kwargs)


def test_compose_rejects_duplicate_names_and_empty_cells():
    with pytest.raises(ParameterError, match=r"unique, repeated: \['r1'\]"):
        compose_cell((DEFAULT_CELL[0], DEFAULT_CELL[0]))
    with pytest.raises(ParameterError, match="at least one robot"):
        compose_cell(())


def test_representative_poses_cover_home_and_the_a1_sector():
    p = DEFAULT_CELL[0]
    poses = representative_poses(p, n_a1=5)
    assert poses.shape == (1 + 5 * len(CELL_ARM_POSES_DEG), 6)
    assert_close(poses[0], KR210_HOME_RAD, rtol=0, what="home first")
    assert_close([poses[:, 0].min(), poses[:, 0].max()], p.a1_sector_rad, rtol=1e-12, what="A1")


def test_export_script_writes_viewer_files_that_compile(tmp_path):
    path = REPO / "scripts" / "export_models.py"
    spec = importlib.util.spec_from_file_location("export_models", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main([str(tmp_path / "out")]) == 0
    names = sorted(path.name for path in (tmp_path / "out").iterdir())
    assert names == ["cell.xml", "r1.xml", "r2.xml", "r3.xml", "r4.xml"]
    cell = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "cell.xml"))
    assert cell.nq == 24 and cell.key("home").id == 0
    robot = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "r1.xml"))
    assert robot.nq == 6 and robot.body("tool").mass[0] == 154.0
