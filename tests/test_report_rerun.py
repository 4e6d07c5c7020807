"""Rerun recordings, read back with rerun's own reader: values, time stamps, 3D, blueprint.

The recordings are written by the command line (axis, cell) and by the
Python API (robot program, a β sweep of the cell); every check compares what
the installed rerun-sdk reads from the .rrd file with arrays simulated again
in the test — bit for bit, on the exact integer-nanosecond time stamps. The
exact checks read full recordings (``--rerun-full``, ``full=True``); the
compact default is checked to hold rows of the trace only, every value change
of a step series and every bucket's extremes (the peaks) exactly. The recipe
of docs/recordings.md for reading a recording back runs as written.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import assert_close, cli_keeping_results

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from energy_sim.cell.layout import build_cell_model  # noqa: E402
from energy_sim.cli import main  # noqa: E402
from energy_sim.exceptions import ParameterError  # noqa: E402
from energy_sim.report import rerun as rec_mod  # noqa: E402
from energy_sim.report.recording import RecordingOutput  # noqa: E402
from energy_sim.report.rerun import (  # noqa: E402
    CellRun,
    beta_sweep,
    cell_total,
    record_cell,
    record_robot,
)
from energy_sim.report.rerun_scene import body_poses, frame_indices  # noqa: E402
from energy_sim.report.rerun_series import DISPLAY_BUCKETS, display_rows, time_ns  # noqa: E402
from energy_sim.robot.kr210 import axis_indices  # noqa: E402
from energy_sim.scenario import build, load_scenario  # noqa: E402

NO_DISPLAY = {"DISPLAY": None, "WAYLAND_DISPLAY": None}


class Recording:
    """The chunks of a .rrd file by entity path (rerun's ``RrdReader``)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        reader = RrdReader(path)
        self.blueprints = reader.blueprints()
        self.chunks = defaultdict(list)
        for chunk in reader.stream().to_chunks():
            self.chunks[chunk.entity_path.lstrip("/")].append(chunk)
        self.blueprint = defaultdict(list)
        for store in self.blueprints:
            for chunk in reader.stream(store=store).to_chunks():
                self.blueprint[chunk.entity_path.lstrip("/")].append(chunk.to_record_batch())

    def column(self, path: str, component: str, static: bool = False) -> tuple:
        """(time stamps [ns] or None, values) of one component, rows in time order."""
        times, values = [], []
        for chunk in self.chunks[path]:
            if chunk.is_static != static:
                continue
            batch = chunk.to_record_batch()
            if component not in batch.column_names:
                continue
            values += batch.column(component).to_pylist()
            if not static:
                times.append(batch.column("sim_time").cast("int64").to_numpy())
        assert values, f"{path}: no {component} ({'static' if static else 'temporal'})"
        if static:
            return None, values
        t = np.concatenate(times)
        order = np.argsort(t, kind="stable")
        return t[order], [values[i] for i in order]

    def scalars(self, path: str) -> tuple[np.ndarray, np.ndarray]:
        t, v = self.column(path, "Scalars:scalars")
        assert all(len(x) == 1 for x in v)
        return t, np.array([x[0] for x in v])

    def style(self, path: str) -> dict:
        """The static components of an entity as {component: first value}."""
        out = {}
        for chunk in self.chunks[path]:
            if chunk.is_static:
                batch = chunk.to_record_batch()
                for name in batch.column_names:
                    if name != "rerun.controls.RowId":
                        out[name] = batch.column(name).to_pylist()[0]
        return out

    def views(self) -> dict[str, tuple[str, str, list[str]]]:
        """Blueprint views: {display name: (class, origin, contents)}."""
        out, contents = {}, {}
        for path, batches in self.blueprint.items():
            for b in batches:
                if "ViewContents:query" in b.column_names:
                    contents[path.rsplit("/", 1)[0]] = b.column("ViewContents:query").to_pylist()[0]
        for path, batches in self.blueprint.items():
            for b in batches:
                if "ViewBlueprint:class_identifier" in b.column_names:
                    name = b.column("ViewBlueprint:display_name").to_pylist()[0][0]
                    kind = b.column("ViewBlueprint:class_identifier").to_pylist()[0][0]
                    origin = b.column("ViewBlueprint:space_origin").to_pylist()[0][0]
                    out[name] = (kind, origin, contents.get(path, []))
        return out

    def tabs(self) -> list[str]:
        return [
            b.column("ContainerBlueprint:display_name").to_pylist()[0][0]
            for batches in self.blueprint.values()
            for b in batches
            if "ContainerBlueprint:display_name" in b.column_names
        ]


def _run_cli(args: list[str]) -> int:
    return main([*args, "--quiet"])


# --- the axis, recorded by the command line ------------------------------------------


@pytest.fixture(scope="module")
def axis_cli(repo_root, tmp_path_factory):
    base = tmp_path_factory.mktemp("axis_rec")
    rrd = base / "axis.rrd"
    scenario = repo_root / "scenarios" / "cartesian_axis.yaml"
    args = [str(scenario), "--out", str(base / "out"), "--rerun", str(rrd), "--rerun-full"]
    rc, kept = cli_keeping_results(args)
    assert rc == 0
    ((setup, study),) = kept
    return Recording(rrd), setup, study


def test_axis_profiles_equal_the_simulation(axis_cli):
    recording, setup, study = axis_cli
    checked = 0
    for test, results in (("test_T", study.test_T), ("test_t1", study.test_t1)):
        for kind, res in results.items():
            for point, x in (("optimum", res.sim.x), ("compare", res.compare_x)):
                samples = setup.profile(test, kind, x).sample(setup.dt_s)
                out, back = setup.axis.round_trip(samples)
                t = np.concatenate([out.t, back.t + samples.t[-1]])
                base = f"axis/{test}/{kind}/{point}"
                for entity, field in (
                    ("position", "q"),
                    ("velocity", "qd"),
                    ("current", "current_A"),
                    ("power", "power_W"),
                ):
                    stamps, values = recording.scalars(f"{base}/{entity}")
                    np.testing.assert_array_equal(stamps, np.round(t * 1e9).astype(np.int64))
                    expected = np.concatenate([getattr(out, field), getattr(back, field)])
                    np.testing.assert_array_equal(values, expected, err_msg=f"{base}/{entity}")
                    checked += 1
                # the recorded power integrates to the study's round-trip energy (Carabin (4))
                if point == "optimum":
                    _, power = recording.scalars(f"{base}/power")
                    e = np.trapezoid(power[: len(out.t)], out.t) + np.trapezoid(
                        power[len(out.t) :], back.t
                    )
                    assert e == pytest.approx(res.sim.E_J, rel=1e-12)
    assert checked == 4 * 2 * 5  # Test T: 3 kinds, Test t1: 2 kinds, 2 points each


def test_axis_time_stamps_are_rounded_not_truncated(axis_cli):
    """0.003 s is 3 000 000 ns (rerun's float seconds would truncate to 2 999 999)."""
    recording, setup, study = axis_cli
    stamps, _ = recording.scalars("axis/test_t1/cycloidal/optimum/power")
    samples = setup.profile("test_t1", "cycloidal", study.test_t1["cycloidal"].sim.x)
    t = samples.sample(setup.dt_s).t
    k = int(np.argmin(np.abs(t - 0.003)))
    assert stamps[k] == round(t[k] * 1e9)
    assert time_ns(np.array([0.003, 1.0 / 3.0])).tolist() == [3_000_000, 333_333_333]


def test_axis_3d_carriage_and_blueprint(axis_cli):
    recording, setup, study = axis_cli
    model = setup.axis.model
    # the rail is static, the carriage moves along x with the recorded position
    rail = recording.style("axis/test_T/cycloidal/optimum/world/base/boxes")
    geom = model.geom("rail").id
    np.testing.assert_allclose(rail["Boxes3D:half_sizes"], [model.geom_size[geom]], rtol=1e-6)
    stamps, moves = recording.column(
        "axis/test_T/cycloidal/optimum/world/carriage", "Transform3D:translation"
    )
    samples = setup.profile("test_T", "cycloidal", study.test_T["cycloidal"].sim.x).sample(
        setup.dt_s
    )
    out, back = setup.axis.round_trip(samples)
    t = np.concatenate([out.t, back.t + samples.t[-1]])
    q = np.concatenate([out.q, back.q])
    frames = frame_indices(t)
    np.testing.assert_array_equal(stamps, np.round(t[frames] * 1e9).astype(np.int64))
    x0 = model.body("carriage").pos[0]
    # positions are float32 in rerun (Transform3D): 1e-7 relative
    np.testing.assert_allclose([m[0][0] for m in moves], x0 + q[frames], rtol=0, atol=1e-8)
    views = recording.views()
    assert views["test_T power [W]"][0] == "TimeSeries"
    assert "axis/test_T/ruckig/optimum/power" in views["test_T power [W]"][2]
    assert views["test_T: carriages"][:2] == ("3D", "axis/test_T")
    assert views["energy summary"][:2] == ("TextDocument", "axis/summary")
    assert sorted(recording.tabs()) == ["test_T", "test_t1"]


# --- the welding cell, recorded by the command line -----------------------------------


@pytest.fixture(scope="module")
def cell_cli(repo_root, tmp_path_factory):
    base = tmp_path_factory.mktemp("cell_rec")
    rrd = base / "cell.rrd"
    scenario = repo_root / "scenarios" / "welding_cell.yaml"
    args = [str(scenario), "--out", str(base / "out"), "--rerun", str(rrd), "--rerun-full"]
    rc, kept = cli_keeping_results(args)
    assert rc == 0
    ((setup, study),) = kept
    return Recording(rrd), setup, study, load_scenario(scenario)


def _periods(setup, study, strategy: str) -> list:
    return [_period(setup, study, k, strategy) for k in range(len(setup.cell.robots))]


def _period(setup, study, k: int, strategy: str):
    e = study.robots[k].runs[strategy]
    robot, timing = setup.cell.robots[k], setup.cell.timing
    return robot.period(e.beta, e.T_b_s, timing), robot.period_motion(e.beta, e.T_b_s, timing)


@pytest.mark.parametrize(
    ("strategy", "k", "entity", "expected"),
    [
        ("O6", 1, "P_ac", lambda tr, m: tr.P_ac),
        ("O6", 1, "A2/tau_m", lambda tr, m: tr.tau_m[:, 1]),
        ("O6", 1, "gamma_br", lambda tr, m: tr.gamma_br),
        ("O6", 3, "U_dc", lambda tr, m: tr.U_dc),
        ("O6", 3, "A6/P_Cu", lambda tr, m: tr.P_Cu[:, 5]),
        ("O1", 0, "P_D", lambda tr, m: tr.P_D),
        ("O1", 2, "A3/omega_m", lambda tr, m: tr.omega_m[:, 2]),
        ("O1", 2, "APPL_RUN", lambda tr, m: m.APPL_RUN[: len(tr.t)]),
        ("O1", 2, "STOPPED", lambda tr, m: m.STOPPED[: len(tr.t)]),
    ],
)
def test_cell_traces_equal_the_simulation(cell_cli, strategy, k, entity, expected):
    recording, setup, study, _ = cell_cli
    period, (motion, _) = _period(setup, study, k, strategy)
    name = setup.cell.robots[k].name
    stamps, values = recording.scalars(f"cell/{strategy}/{name}/{entity}")
    np.testing.assert_array_equal(stamps, np.round(period.trace.t * 1e9).astype(np.int64))
    np.testing.assert_array_equal(values, np.asarray(expected(period.trace, motion), dtype=float))


def test_cell_total_integrates_to_the_cell_energy(cell_cli):
    """∫ cell P_ac dt over the period = Σ_k E_k (Meike (42)), per recorded strategy."""
    recording, setup, study, _ = cell_cli
    for strategy in ("O1", "O6"):
        stamps, total = recording.scalars(f"cell/{strategy}/P_ac")
        periods = [_period(setup, study, k, strategy)[0] for k in range(4)]
        t = np.unique(np.concatenate([p.trace.t for p in periods]))  # every robot's rows
        np.testing.assert_array_equal(stamps, np.round(t * 1e9).astype(np.int64))
        end = max(p.period_s for p in periods)
        assert all(p.period_s == pytest.approx(end, abs=1e-9) for p in periods)
        energy = float(np.sum(total * np.diff(np.append(t, end))))
        assert energy == pytest.approx(study.cell_energy_J(strategy), rel=1e-12)
    assert "cell/O2/P_ac" not in recording.chunks  # only the scenario's trace strategies


def test_cell_styles_units_and_summary(cell_cli):
    recording, *_ = cell_cli
    style = recording.style("cell/O6/R2/A2/tau_m")
    assert style["SeriesLines:names"] == ["R2 A2 tau_m [N·m]"]
    assert style["unit"] == ["N·m"] and style["column"] == ["A2_tau_m_Nm"]
    assert style["SeriesLines:interpolation_mode"] == [2]  # StepAfter: rows hold until the next
    assert recording.style("cell/O1/R1/P_ac")["SeriesLines:names"] == ["R1 P_ac [W]"]
    assert recording.style("cell/O1/P_ac")["SeriesLines:names"] == ["O1 cell P_ac [W]"]
    (text,) = recording.style("cell/summary")["TextDocument:text"]
    assert "| O6 | 0.1 |" in text and "cell [kJ]" in text
    _, bars = recording.column("cell/summary/E_kJ", "BarChart:values", static=True)
    assert bars  # one bar per recorded run


def test_cell_3d_scene_and_robot_poses(cell_cli):
    recording, setup, study, scenario = cell_cli
    # static car body and skid, from mjcf/cell/cell.xml
    car = recording.style("cell/scene/car_body/boxes")
    assert car["Boxes3D:labels"] == ["car_lower", "car_cabin"]
    skid = recording.style("cell/scene/skid/boxes")
    assert len(skid["Boxes3D:half_sizes"]) == 6
    # every robot in every run: base pose (static) and its links over time
    placements = {p.name: p for p in scenario.spec.placements()}
    cell_model = build_cell_model(tuple(placements.values()), with_static_parts=False)
    data = mujoco.MjData(cell_model)
    for strategy, k in (("O6", 1), ("O1", 3)):
        name = setup.cell.robots[k].name
        mount = recording.style(f"cell/{strategy}/world/{name}")
        np.testing.assert_allclose(mount["Transform3D:translation"][0], placements[name].pos_m)
        caps = recording.style(f"cell/{strategy}/world/{name}/link_2/capsules")
        model = setup.cell.robots[k].robot.model
        arm = model.geom("link_2_arm").id
        assert caps["Capsules3D:lengths"][caps["Capsules3D:labels"].index("link_2_arm")] == (
            pytest.approx(2 * model.geom_size[arm][1], rel=1e-6)
        )
        _, (motion, _) = _period(setup, study, k, strategy)
        stamps, pos = recording.column(
            f"cell/{strategy}/world/{name}/link_6", "Transform3D:translation"
        )
        frames = frame_indices(motion.t)
        np.testing.assert_array_equal(stamps, np.round(motion.t[frames] * 1e9).astype(np.int64))
        # decimated to at most 30 Hz, never leaving a gap longer than 1/30 s + a sample step
        assert len(frames) <= 30 * motion.t[-1] + 2 and len(frames) < len(motion.t) / 10
        assert np.diff(motion.t[frames]).max() <= 1 / 30 + np.diff(motion.t).max() + 1e-12
        # cross-check against the composed cell: mount ∘ robot-model pose = cell-model pose
        f = len(frames) // 2
        idx = axis_indices(cell_model, f"{name}/")
        data.qpos[idx.qpos] = motion.q[frames[f]]
        mujoco.mj_kinematics(cell_model, data)
        yaw = math.radians(placements[name].yaw_deg)
        rot = np.array(
            [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
        )
        world = rot @ np.array(pos[f][0]) + np.array(placements[name].pos_m)
        # float32 positions (rerun) at ~4 m from the origin: 1e-6 m
        assert_close(world, data.body(f"{name}/link_6").xpos, rtol=0, atol=1e-6, what="link_6")


def test_cell_blueprint(cell_cli):
    recording, *_ = cell_cli
    assert len(recording.blueprints) == 1
    views = recording.views()
    kind, origin, contents = views["O6: cell"]
    assert (kind, origin) == ("3D", "cell")
    assert contents == ["cell/scene/**", "cell/O6/world/**"]
    kind, _, contents = views["O6 R3 power [W]"]
    assert kind == "TimeSeries" and "cell/O6/R3/P_ac" in contents and "cell/O6/R3/P_D" in contents
    every = ["cell/O1/P_ac", "cell/O6/P_ac", "cell/O7/P_ac"]
    assert views["cell P_ac of every run [W]"][2] == every
    assert views["cell energy per run [kJ]"][:2] == ("BarChart", "cell/summary/E_kJ")
    assert sorted(recording.tabs()) == ["O1", "O6", "O7", "compare"]


# --- the Python API: a robot program and a β sweep of the cell ------------------------


@pytest.fixture(scope="module")
def robot_rec(repo_root, tmp_path_factory):
    setup = build(load_scenario(repo_root / "scenarios" / "kr210_spot_welding.yaml"))
    run = setup.run()
    path = tmp_path_factory.mktemp("robot_rec") / "robot.rrd"
    rec = rr.RecordingStream("energy_sim_test")
    rec.save(path)
    recorded = record_robot(rec, setup, run, columns=["P_ac_W", "U_dc_V", "A2_q_rad"], full=True)
    rec.flush()
    rec.disconnect()
    return Recording(path), setup, run, recorded


def test_robot_api_records_the_chosen_columns(robot_rec):
    recording, _, run, recorded = robot_rec
    assert recorded == rec_mod.Recorded("robot_program", "robot")
    stamps, values = recording.scalars("robot/A2/q")
    np.testing.assert_array_equal(values, run.motion.q[: len(run.trace.t), 1])
    np.testing.assert_array_equal(stamps, np.round(run.trace.t * 1e9).astype(np.int64))
    np.testing.assert_array_equal(recording.scalars("robot/U_dc")[1], run.trace.U_dc)
    assert recording.style("robot/A2/q")["SeriesLines:names"] == ["A2 q [rad]"]
    assert "robot/P_rec" not in recording.chunks  # not asked for
    np.testing.assert_array_equal(recording.scalars("robot/IN_HOME")[1], run.motion.IN_HOME[:-1])
    (text,) = recording.style("robot/summary")["TextDocument:text"]
    assert f"{run.ledger.E_ac_J / 1e3:.3f} kJ from the grid" in text


def test_robot_poses_are_forward_kinematics(robot_rec):
    recording, setup, run, _ = robot_rec
    model = setup.robot.model
    frames = frame_indices(run.motion.t)
    pos, quat = body_poses(
        model, [model.body("link_4").id], run.motion.q[frames], axis_indices(model).qpos
    )
    stamps, t = recording.column("robot/world/link_4", "Transform3D:translation")
    _, q = recording.column("robot/world/link_4", "Transform3D:quaternion")
    np.testing.assert_array_equal(stamps, np.round(run.motion.t[frames] * 1e9).astype(np.int64))
    np.testing.assert_allclose(np.array([x[0] for x in t]), pos[:, 0], rtol=0, atol=1e-6)
    np.testing.assert_allclose(np.array([x[0] for x in q]), quat[:, 0], rtol=0, atol=1e-7)
    # the base is welded to the world: one static pose
    assert recording.style("robot/world/base")["Transform3D:translation"] == [[0.0, 0.0, 0.0]]
    # at the home pose the flange sits where MuJoCo puts it (independent forward kinematics)
    d = mujoco.MjData(model)
    d.qpos[axis_indices(model).qpos] = run.motion.q[0]
    mujoco.mj_kinematics(model, d)
    assert_close(t[0][0], d.body("link_4").xpos, rtol=0, atol=1e-6, what="link_4 at t = 0")


def test_cell_beta_sweep_api(cell_cli, tmp_path):
    _, setup, _, _ = cell_cli
    path = tmp_path / "sweep.rrd"
    rec = rr.RecordingStream("energy_sim_test")
    rec.save(path)
    runs = beta_sweep([0.7, 1.0], 5.0)
    recorded = record_cell(rec, setup, None, runs, columns=["P_ac_W"], pose_rate_hz=10.0, full=True)
    rec.flush()
    rec.disconnect()
    assert recorded.runs == ("beta_0.7", "beta_1") and recorded.robots == ("R1", "R2", "R3", "R4")
    recording = Recording(path)
    robot = setup.cell.robots[2]
    period = robot.period(0.7, 5.0, setup.cell.timing)
    np.testing.assert_array_equal(recording.scalars("cell/beta_0.7/R3/P_ac")[1], period.trace.P_ac)
    stamps, _ = recording.column("cell/beta_1/world/R3/link_1", "Transform3D:quaternion")
    assert 9 <= len(stamps) / period.period_s <= 11  # 10 Hz poses
    views = recording.views()
    assert views["beta_0.7 cell P_ac [W]"][2] == ["cell/beta_0.7/P_ac"]


def test_cell_run_errors(cell_cli):
    _, setup, study, _ = cell_cli
    rec = rr.RecordingStream("energy_sim_test")  # no sink: nothing is written
    with pytest.raises(ParameterError, match="runs: strategy 'O6' needs the study"):
        record_cell(rec, setup, None, ["O6"])
    with pytest.raises(ParameterError, match="runs: 'O8' is not a strategy; allowed: O1, O2"):
        record_cell(rec, setup, study, ["O8"])
    with pytest.raises(ParameterError, match="run name 'O1': must be one path part, unique"):
        record_cell(rec, setup, study, ["O1", CellRun("O1", 1.0, 20.0)])
    with pytest.raises(ParameterError, match=r"run x: beta = \(1.0, 1.0\): give one value or one"):
        record_cell(rec, setup, study, [CellRun("x", (1.0, 1.0), 5.0)])
    with pytest.raises(ParameterError, match="run name = 'a b': must be an entity path"):
        record_cell(rec, setup, study, [CellRun("a b", 1.0, 5.0)])
    with pytest.raises(ParameterError, match=r"columns = \['P_xx_W'\]: not trace columns"):
        record_cell(rec, setup, study, ["O1"], columns=["P_xx_W"])


def test_cell_total_of_step_signals():
    t, total = cell_total(
        [
            (np.array([0.0, 1.0, 3.0]), np.array([1.0, 2.0, 3.0])),
            (np.array([0.0, 2.0]), np.array([10.0, 20.0])),
        ]
    )
    np.testing.assert_array_equal(t, [0.0, 1.0, 2.0, 3.0])
    np.testing.assert_array_equal(total, [11.0, 12.0, 22.0, 23.0])


def test_frame_indices():
    t = np.concatenate([np.arange(0, 1, 1e-3), 1 + np.arange(0, 2, 0.05)])
    idx = frame_indices(t, 30.0)
    assert idx[0] == 0 and idx[-1] == len(t) - 1 and np.all(np.diff(idx) > 0)
    assert abs(len(idx) - 30 * t[-1]) <= 30 * 0.05 * 40  # 30 Hz, coarser where t is coarser
    with pytest.raises(ParameterError, match=r"pose_rate_hz = 0\.0 Hz: must be > 0"):
        frame_indices(t, 0.0)


# --- compact recordings: the rows of the trace a viewer needs, every peak exact -------


def _check_compact(recording: Recording, path: str, t: np.ndarray, v: np.ndarray) -> str:
    """The compact series ``path`` against its trace (t [s], v): rows of the trace only, at
    most 2·DISPLAY_BUCKETS + 2; its decimation's promise (every change, or every bucket's
    extremes: the peaks at their own times); returns the decimation."""
    stamps, values = recording.scalars(path)
    style = recording.style(path)
    (decimation,), (rows,) = style["decimation"], style["rows"]
    assert rows == len(t) and len(stamps) <= 2 * DISPLAY_BUCKETS + 2, path
    ns = np.round(t * 1e9).astype(np.int64)
    # each sent row is a row of the trace, at its time stamp, with its exact value (rows
    # can share a stamp: the axis' way back starts at the way out's end time)
    lo, hi = np.searchsorted(ns, stamps, "left"), np.searchsorted(ns, stamps, "right")
    rows = zip(lo, hi, values, strict=True)
    idx = np.array([next((i for i in range(a, b) if v[i] == x), -1) for a, b, x in rows])
    assert (idx >= 0).all(), (path, values[idx < 0][:3])
    assert idx[0] == 0 and ns[idx[-1]] == ns[-1], path
    if decimation == "changes":  # the staircase of every row
        held = values[np.searchsorted(stamps, ns, side="right") - 1]
        np.testing.assert_array_equal(held, v, err_msg=path)
    elif decimation == "envelope":
        bucket = np.minimum(((t - t[0]) * (DISPLAY_BUCKETS / (t[-1] - t[0]))).astype(int), 999)
        for reduce in (np.max, np.min):
            for b in np.unique(bucket):
                assert reduce(v[idx][bucket[idx] == b]) == reduce(v[bucket == b]), (path, b)
    else:
        assert decimation == "all" and len(stamps) == len(t), path
    assert values.max() == v.max() and values.min() == v.min(), path  # the peaks, exactly
    assert stamps[np.argmax(values)] == ns[np.argmax(v)], path  # at their own time stamps
    return decimation


@pytest.fixture(scope="module")
def cell_compact(cell_cli, tmp_path_factory):
    """The CLI's strategies recorded compact (the default) from the study of ``cell_cli``."""
    _, setup, study, loaded = cell_cli
    path = tmp_path_factory.mktemp("cell_compact") / "cell.rrd"
    rec = rr.RecordingStream("energy_sim_test")
    rec.save(path)
    record_cell(rec, setup, study, list(loaded.spec.traces))
    rec.flush()
    rec.disconnect()
    return path, Recording(path)


def test_compact_cell_recording_keeps_every_peak(cell_cli, cell_compact):
    """The default recording: per series its changes or each time bucket's lowest and
    highest row — the peak power and the chopper's spikes exactly, at their times."""
    full, setup, study, _ = cell_cli
    path, recording = cell_compact
    kinds = set()
    for strategy, k in (("O1", 2), ("O6", 1), ("O6", 3)):  # R3 of O1: six chopper rows
        period, (motion, _) = _period(setup, study, k, strategy)
        tr, base = period.trace, f"cell/{strategy}/{setup.cell.robots[k].name}"
        assert tr.P_D.max() > 0  # the chopper fires in this period
        for entity, values in (
            ("P_ac", tr.P_ac),
            ("P_D", tr.P_D),
            ("P_rec", tr.P_rec),
            ("A2/tau_m", tr.tau_m[:, 1]),
            ("U_dc", tr.U_dc),
            ("gamma_br", tr.gamma_br.astype(float)),
            ("STOPPED", motion.STOPPED[: len(tr.t)].astype(float)),
        ):
            kinds.add(_check_compact(recording, f"{base}/{entity}", tr.t, values))
    assert kinds == {"changes", "envelope"}
    assert recording.style("cell/O6/R2/gamma_br")["decimation"] == ["changes"]
    assert recording.style("cell/O6/R2/P_ac")["decimation"] == ["envelope"]
    assert full.style("cell/O6/R2/P_ac")["decimation"] == ["all"]  # --rerun-full
    # the cell total: its peak is in the compact series too
    t, total = cell_total([(p.trace.t, p.trace.P_ac) for p, _ in _periods(setup, study, "O6")])
    _check_compact(recording, "cell/O6/P_ac", t, total)
    # the same entities and blueprint as the full recording, ~12x smaller (bundled cell)
    assert recording.views() == full.views()
    assert set(recording.chunks) == set(full.chunks)
    assert path.stat().st_size < full.path.stat().st_size / 6


def test_display_rows():
    rng = np.random.default_rng(23)
    t = np.cumsum(rng.uniform(1e-3, 5e-2, 30_000))  # uneven steps, as in a cell period
    v = rng.normal(size=len(t))
    v[12_345] = 40.0  # a spike one row wide
    rows, kind = display_rows(t, v, step=True, buckets=100)
    assert kind == "envelope" and len(rows) <= 202 and rows[0] == 0 and rows[-1] == len(t) - 1
    assert np.all(np.diff(rows) > 0) and 12_345 in rows
    bucket = np.minimum(((t - t[0]) * (100 / (t[-1] - t[0]))).astype(int), 99)
    for b in range(100):
        inside = rows[bucket[rows] == b]
        assert v[inside].max() == v[bucket == b].max() and v[inside].min() == v[bucket == b].min()
    # a step signal with few changes: its changes (the same staircase), not an envelope
    steps = np.repeat(rng.integers(0, 2, 300).astype(float), 100)
    rows, kind = display_rows(t, steps, step=True, buckets=100)
    assert kind == "changes" and len(rows) < 202
    held = steps[rows][np.searchsorted(rows, np.arange(len(t)), "right") - 1]
    np.testing.assert_array_equal(held, steps)
    assert display_rows(t, steps, step=False, buckets=100)[1] == "envelope"  # lines: no steps
    assert display_rows(t[:202], v[:202], buckets=100)[1] == "all"
    np.testing.assert_array_equal(display_rows(t[:50], v[:50])[0], np.arange(50))


def test_cli_records_compact_by_default(repo_root, axis_cli, tmp_path):
    """``--rerun`` alone: the compact recording (the axis: its long profiles enveloped,
    linear, so no "changes"), smaller than ``--rerun-full``'s; the same entities."""
    full, setup, study = axis_cli
    rrd = tmp_path / "axis.rrd"
    scenario = str(repo_root / "scenarios" / "cartesian_axis.yaml")
    assert _run_cli([scenario, "--out", str(tmp_path / "out"), "--rerun", str(rrd)]) == 0
    recording = Recording(rrd)
    kinds = {}
    for path in recording.chunks:
        style = recording.style(path)
        if "decimation" in style:
            kinds[path] = style["decimation"][0]
            assert full.style(path)["decimation"] == ["all"]
    assert set(kinds.values()) == {"all", "envelope"} and len(kinds) == 10 * 8
    power = "axis/test_T/cycloidal/optimum/power"
    x = study.test_T["cycloidal"].sim.x
    samples = setup.profile("test_T", "cycloidal", x).sample(setup.dt_s)
    out, back = setup.axis.round_trip(samples)
    t = np.concatenate([out.t, back.t + samples.t[-1]])  # the way back starts where out ends
    assert kinds[power] == "envelope"
    _check_compact(recording, power, t, np.concatenate([out.power_W, back.power_W]))
    assert set(recording.chunks) == set(full.chunks)
    assert rrd.stat().st_size < full.path.stat().st_size


@pytest.mark.parametrize(
    ("scenario", "flags", "message"),
    [
        (
            "cartesian_axis",
            ["--rerun-full"],
            "--rerun-full: needs --rerun PATH.rrd or --spawn (a recording)",
        ),
        (
            "cartesian_axis",
            ["--traces-full"],
            "--traces-full: a cartesian_axis scenario writes no trace files; allowed kinds: "
            "robot_program, welding_cell",
        ),
    ],
)
def test_full_flags_without_their_outputs_exit_2(
    repo_root, tmp_path, capsys, scenario, flags, message
):
    out = tmp_path / "out"
    path = repo_root / "scenarios" / f"{scenario}.yaml"
    assert main([str(path), "--out", str(out), "--quiet", *flags]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"energy-sim: error: {message}"]
    assert not out.exists()


def _docs_blocks(repo_root: Path, heading: str) -> list[str]:
    """The python code blocks of one section (``## heading``) of docs/recordings.md."""
    text = (repo_root / "docs" / "recordings.md").read_text(encoding="utf-8")
    section = text.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_the_docs_recipe_reads_a_recording_back(
    repo_root, robot_rec, tmp_path, monkeypatch, capsys
):
    """docs/recordings.md's recipe, as written: it records the bundled robot program
    (compact), reads a series and its style back and finds the run's peak exactly; its
    reader gives a full recording's values bit for bit."""
    import tempfile

    (block,) = _docs_blocks(repo_root, "Reading a recording back")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # its recording goes here
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "docs_recipe"}
    exec(compile(block, "docs/recordings.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert re.search(r"^P_ac \[W\]: \d+ of 40007 rows \(envelope\)$", out, flags=re.M), out
    assert re.search(r"^peak \d+\.\d W at t = \d+\.\d{3} s$", out, flags=re.M), out
    assert list(tmp_path.glob("*/robot.rrd"))
    # the recipe's reader on a full recording (--rerun-full / full=True): bit for bit
    recording, _, run, _ = robot_rec
    t, U_dc = namespace["read_series"](recording.path, "/robot/U_dc")
    np.testing.assert_array_equal(U_dc, run.trace.U_dc)
    np.testing.assert_array_equal(np.round(t * 1e9), np.round(run.trace.t * 1e9))
    style = namespace["read_style"](recording.path, "/robot/U_dc")
    assert style["decimation"] == "all" and style["rows"] == len(run.trace.t)


# --- the command line: flags, paths, atomic files, no rerun without them --------------


def test_rerun_is_not_imported_without_the_flags(repo_root, tmp_path):
    code = (
        "import sys\nfrom energy_sim.cli import main\n"
        f"rc = main([{str(repo_root / 'scenarios' / 'cartesian_axis.yaml')!r}, '--out', "
        f"{str(tmp_path / 'out')!r}, '--quiet'{{extra}}])\n"
        "print(rc, 'rerun' in sys.modules, 'rerun_bindings' in sys.modules)"
    )
    plain = subprocess.run(
        [sys.executable, "-c", code.format(extra="")], capture_output=True, text=True, check=True
    )
    assert plain.stdout.strip().splitlines()[-1] == "0 False False"
    # with --rerun the recording runs in a forked process (rerun stays out of this one),
    # or here if asked to (then rerun is imported: the check above can fail)
    for inline, expected in (("", "0 False False"), ("1", "0 True True")):
        rrd = tmp_path / f"a{inline}.rrd"
        flagged = subprocess.run(
            [sys.executable, "-c", code.format(extra=f", '--rerun', {str(rrd)!r}")],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "ENERGY_SIM_RECORD_INLINE": inline},
        )
        assert flagged.stdout.strip().splitlines()[-1] == expected and rrd.is_file()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: d / "nope" / "x.rrd", "--rerun {p}: folder {d}/nope does not exist"),
        (lambda d: d, "--rerun {p}: is a folder; give a file name ending in .rrd"),
        (lambda d: d / "x.txt", "--rerun {p}: must be a file name ending in .rrd"),
        (
            lambda d: d / "out" / "sub" / "x.rrd",
            "--rerun {p}: inside the output folder {d}/out but not directly in it",
        ),
    ],
)
def test_bad_recording_paths_exit_2_before_any_work(repo_root, tmp_path, capsys, make, message):
    (tmp_path / "out").mkdir()
    p = make(tmp_path)
    scenario = repo_root / "scenarios" / "welding_cell.yaml"  # would take seconds to compute
    rc = main([str(scenario), "--out", str(tmp_path / "out"), "--rerun", str(p), "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "energy-sim: error: " + message.format(p=p, d=tmp_path)
    )
    assert list((tmp_path / "out").iterdir()) == []  # nothing computed, nothing written


def test_recording_in_the_run_folder_belongs_to_the_run(repo_root, tmp_path, capsys):
    out = tmp_path / "out"
    scenario = str(repo_root / "scenarios" / "cartesian_axis.yaml")
    for _ in range(2):  # a second run replaces the first one's files, recording included
        assert main([scenario, "--out", str(out), "--rerun", str(out / "run.rrd"), "--quiet"]) == 0
    marker = (out / ".energy_sim_run").read_text().splitlines()
    assert "run.rrd" in [line.split("\t")[0] for line in marker[1:]]  # name, type, size, mtime
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [".energy_sim_run"]
    assert Recording(out / "run.rrd").scalars("axis/test_T/cycloidal/optimum/power")[1].size
    assert f"wrote {out / 'run.rrd'}" in capsys.readouterr().out


def test_failed_recording_leaves_no_file_and_no_run(repo_root, tmp_path, monkeypatch, capsys):
    rrd = tmp_path / "x.rrd"
    earlier = b"RRF2\x00/\x00\x00\x0a\x0aenergy_sim: an earlier recording"  # one of ours
    rrd.write_bytes(earlier)

    def broken(rec, setup, study, **kwargs):
        rec.log("axis/partial", rr.Scalars(1.0))
        raise ParameterError("recording failed half-way")

    monkeypatch.setattr(rec_mod, "record_axis", broken)
    out = tmp_path / "out"
    scenario = str(repo_root / "scenarios" / "cartesian_axis.yaml")
    assert main([scenario, "--out", str(out), "--rerun", str(rrd), "--quiet"]) == 2
    assert "recording failed half-way" in capsys.readouterr().err
    assert rrd.read_bytes() == earlier
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.rrd"]  # no temp file, no run folder


def test_spawn_without_a_display(repo_root, tmp_path, monkeypatch, capsys):
    for name in NO_DISPLAY:
        monkeypatch.delenv(name, raising=False)
    scenario = str(repo_root / "scenarios" / "cartesian_axis.yaml")
    rrd = tmp_path / "a.rrd"
    assert (
        main([scenario, "--out", str(tmp_path / "o1"), "--rerun", str(rrd), "--spawn", "--quiet"])
        == 0
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "energy-sim: warning: --spawn: cannot open a rerun viewer (no display: DISPLAY and "
        f"WAYLAND_DISPLAY are unset); open the recording with `rerun {rrd}`"
    ]
    assert rrd.is_file()
    assert main([scenario, "--out", str(tmp_path / "o2"), "--spawn", "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "energy-sim: warning: --spawn: cannot open a rerun viewer (no display: DISPLAY and "
        "WAYLAND_DISPLAY are unset); nothing is recorded"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.rrd", "o1", "o2"]


def test_recording_output_checks(tmp_path, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":0")
    out = RecordingOutput.check(tmp_path / "r.rrd", True, tmp_path / "out")
    assert out.path == tmp_path.resolve() / "r.rrd" and not out.in_run_folder
    assert out.spawn is (out.warning is None)
    inside = RecordingOutput.check(tmp_path / "out" / "r.rrd", False, tmp_path / "out")
    assert inside.in_run_folder and inside.warning is None


def test_welding_cell_scenario_key_traces_format(repo_root, tmp_path):
    data = yaml.safe_load((repo_root / "scenarios" / "welding_cell.yaml").read_text())
    data["traces_format"] = "xlsx"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(
        Exception, match=r"traces_format = 'xlsx': input should be 'parquet' or 'csv'"
    ):
        load_scenario(bad)


def test_a_failing_run_stops_its_recording(repo_root, tmp_path, monkeypatch, capsys):
    """The outputs fail while the recording runs beside them: no recording, no temp file."""
    import energy_sim.cli as cli
    from energy_sim.exceptions import OutputError

    def full_disk(*args, **kwargs):
        raise OutputError("disk full")

    monkeypatch.setattr(cli, "write_json", full_disk)
    rrd = tmp_path / "x.rrd"
    scenario = str(repo_root / "scenarios" / "cartesian_axis.yaml")
    assert main([scenario, "--out", str(tmp_path / "out"), "--rerun", str(rrd), "--quiet"]) == 2
    assert capsys.readouterr().err.strip() == f"energy-sim: error: {scenario}: disk full"
    assert list(tmp_path.iterdir()) == []


def test_geometry_of_every_drawable_kind(tmp_path):
    """Meshes (compiled vertices in the body frame), spheres and ellipsoids; planes, hidden
    groups and transparent geoms are left out; a free body moves, a welded one is static."""
    from energy_sim.report.rerun_scene import drawable_bodies, log_geometry, log_poses

    xml = """
    <mujoco>
      <asset>
        <mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/>
      </asset>
      <worldbody>
        <geom name="floor" type="plane" size="1 1 0.1"/>
        <body name="fixed" pos="0 0 1">
          <geom name="ball" type="sphere" size="0.1" rgba="1 0 0 1"/>
          <geom name="egg" type="ellipsoid" size="0.1 0.2 0.3" pos="0.5 0 0"/>
          <geom name="hidden" type="box" size="1 1 1" group="3"/>
          <geom name="clear" type="box" size="1 1 1" rgba="1 1 1 0"/>
        </body>
        <body name="arm" pos="1 0 0">
          <joint name="j" type="hinge" axis="0 0 1"/>
          <geom name="tet" type="mesh" mesh="tet" pos="0.2 0 0" euler="0 0 90"/>
        </body>
      </worldbody>
    </mujoco>
    """
    model = mujoco.MjModel.from_xml_string(xml)
    bodies = drawable_bodies(model)
    assert [(b.path, b.moving) for b in bodies] == [("fixed", False), ("arm", True)]
    path = tmp_path / "geoms.rrd"
    rec = rr.RecordingStream("energy_sim_test")
    rec.save(path)
    assert log_geometry(rec, "scene", model, bodies) == 3
    t = np.linspace(0.0, 1.0, 101)
    q = (np.pi / 2 * t)[:, None]
    log_poses(rec, "scene", model, bodies, t, q, [0], rate_hz=10.0)
    rec.flush()
    rec.disconnect()
    recording = Recording(path)
    eggs = recording.style("scene/fixed/ellipsoids")
    assert eggs["Ellipsoids3D:labels"] == ["ball", "egg"]
    np.testing.assert_allclose(eggs["Ellipsoids3D:half_sizes"], [[0.1] * 3, [0.1, 0.2, 0.3]])
    assert eggs["Ellipsoids3D:colors"][0] == 0xFF0000FF  # RGBA packed
    mesh = recording.style("scene/arm/mesh_tet")
    g = model.geom("tet").id
    m = model.geom_dataid[g]
    verts = model.mesh_vert[model.mesh_vertadr[m] : model.mesh_vertadr[m] + model.mesh_vertnum[m]]
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    expected = verts @ rot.reshape(3, 3).T + model.geom_pos[g]
    np.testing.assert_allclose(mesh["Mesh3D:vertex_positions"], expected, rtol=0, atol=1e-6)
    assert len(mesh["Mesh3D:triangle_indices"]) == model.mesh_facenum[m]
    assert not any("hidden" in p or "clear" in p or "floor" in p for p in recording.chunks)
    assert recording.style("scene/fixed")["Transform3D:translation"] == [[0.0, 0.0, 1.0]]
    stamps, quat = recording.column("scene/arm", "Transform3D:quaternion")
    np.testing.assert_array_equal(stamps, np.round(t[::10] * 1e9).astype(np.int64))  # 10 Hz
    half = np.pi / 4 * t[-1]  # the hinge turned by pi/2 about z at the end
    np.testing.assert_allclose(quat[-1][0], [0, 0, math.sin(half), math.cos(half)], atol=1e-7)


def test_spawn_opens_a_viewer_on_the_complete_file(repo_root, tmp_path, monkeypatch, capsys):
    """With a display, ``--rerun F --spawn`` starts ``rerun F`` once the run is complete."""
    import time

    from energy_sim.report import recording as recording_mod

    seen = tmp_path / "viewer_args.txt"
    fake = tmp_path / "fake_rerun"
    fake.write_text(f'#!/bin/sh\nprintf "%s\\n" "$@" > {seen}\n')
    fake.chmod(0o755)
    monkeypatch.setattr(recording_mod, "viewer_executable", lambda: str(fake))
    monkeypatch.setenv("DISPLAY", ":0")
    out, rrd = tmp_path / "out", tmp_path / "out" / "r.rrd"
    scenario = str(repo_root / "scenarios" / "cartesian_axis.yaml")
    assert main([scenario, "--out", str(out), "--rerun", str(rrd), "--spawn", "--quiet"]) == 0
    assert capsys.readouterr().err == ""  # no warning: a viewer could start
    for _ in range(100):  # the viewer is detached: wait for it to have run
        if seen.exists() and seen.read_text():
            break
        time.sleep(0.05)
    assert seen.read_text().split() == [str(rrd.resolve())]
    assert Recording(rrd).scalars("axis/test_T/trapezoidal/optimum/power")[1].size
