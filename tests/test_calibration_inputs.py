"""Bad input to a calibration: one line naming the file, the key, the value; exit 2, no output."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from energy_sim.cli import main
from energy_sim.io.power_log import write_power_log

P_CAB = {"key": "robot.drive.P_cab_W", "min": 100.0, "max": 600.0}


@pytest.fixture()
def program(repo_root):
    return str(repo_root / "scenarios" / "kr210_spot_welding.yaml")  # a 40 s run


@pytest.fixture()
def cell(repo_root):
    return str(repo_root / "scenarios" / "welding_cell.yaml")


def _run(tmp_path, capsys, doc) -> str:
    path = tmp_path / "calib.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    out = tmp_path / "out"
    rc = main([str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert not out.exists()  # nothing written
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"energy-sim: error: {path}: "), lines[0]
    return lines[0].removeprefix(f"energy-sim: error: {path}: ")


def _doc(base, parameters=(P_CAB,), measured=(), targets=({"quantity": "E_ac_kJ", "value": 50},)):
    return {
        "kind": "calibration",
        "scenario": base,
        "measured": list(measured),
        "targets": list(targets),
        "parameters": list(parameters),
    }


def test_unknown_key_names_what_is_allowed(tmp_path, capsys, program):
    msg = _run(
        tmp_path, capsys, _doc(program, [{"key": "robot.drive.P_cabinet_W", "min": 1, "max": 2}])
    )
    assert msg == (
        "parameters[0].key = 'robot.drive.P_cabinet_W': unknown key 'P_cabinet_W' in "
        "robot.drive; allowed: motors, inverters, bus, rectifier, P_cab_W"
    )


def test_index_out_of_range_and_non_numbers(tmp_path, capsys, program, cell):
    msg = _run(
        tmp_path, capsys, _doc(program, [{"key": "robot.friction.K_c_Nm.6", "min": 0, "max": 1}])
    )
    assert msg.endswith("unknown key 6 in robot.friction.K_c_Nm; allowed: 0, 1, 2, 3, 4, 5")
    msg = _run(tmp_path, capsys, _doc(program, [{"key": "robot.friction", "min": 0, "max": 1}]))
    assert msg.endswith("robot.friction is a section, not a real number")
    msg = _run(
        tmp_path,
        capsys,
        _doc(program, [{"key": "robot.drive.motors.0.pole_pairs", "min": 1, "max": 8}]),
    )
    assert msg.endswith("robot.drive.motors.0.pole_pairs is an integer setting, not a real number")
    msg = _run(
        tmp_path,
        capsys,
        _doc(
            cell,
            [{"key": "definitions.cell_drive.motors.0.R_s0_ohm", "min": 0.1, "max": 1}],
            targets=[{"quantity": "E_ref_kJ", "value": 280}],
        ),
    )
    assert "definitions is not read by the model" in msg and "robots.*.robot.drive.P_cab_W" in msg


def test_bounds_must_contain_the_start(tmp_path, capsys, program):
    msg = _run(
        tmp_path, capsys, _doc(program, [{"key": "robot.drive.P_cab_W", "min": 300, "max": 600}])
    )
    assert msg == (
        "parameters[0]: start = 254.0 (the base scenario's value) lies outside [min, max] = "
        "[300.0, 600.0]; widen the bounds or give start:"
    )
    msg = _run(tmp_path, capsys, _doc(program, [{**P_CAB, "start": 700}]))
    assert msg == "parameters[0].start = 700.0: must lie within [min, max] = [100.0, 600.0]"
    msg = _run(tmp_path, capsys, _doc(program, [{**P_CAB, "min": 700}]))
    assert msg == "parameters[0].max = 600.0: must be > min = 700.0"


def test_a_bound_where_the_physics_is_invalid(tmp_path, capsys, program):
    key = {"key": "robot.drive.motors.1.R_s0_ohm", "min": 0.1, "max": 1.5}
    msg = _run(tmp_path, capsys, _doc(program, [key]))
    assert msg.startswith("parameters[0].max = 1.5: the base scenario is invalid there (")
    assert "robot.drive.motors[1].eta_N = 0.95: rated losses" in msg and msg.endswith(
        "narrow the bounds"
    )


def _log(tmp_path, name, t, P):
    write_power_log(tmp_path / name, t, P)
    return {"power_csv": name}


def test_a_log_that_does_not_cover_the_run(tmp_path, capsys, program):
    t = np.arange(0.0, 20.0, 0.02)
    msg = _run(
        tmp_path,
        capsys,
        _doc(program, measured=[_log(tmp_path, "short.csv", t, 1e3 + 0 * t)], targets=[]),
    )
    assert msg == (
        "measured[0].power_csv = 'short.csv': the log has samples at t_s = 0 .. 19.98 s, "
        "the run needs 0 .. 40 s (t0_s plus the run's 40 s); record the whole run or set t0_s"
    )


@pytest.mark.parametrize(
    ("rows", "expected"),
    [
        (
            "t_s,P_ac_W\n0.0,100\n0.05,120\n0.04,130\n",
            "line 4: t_s = 0.04 does not increase (previous 0.05)",
        ),
        ("t_s,P_ac_W\n0.0,100\n0.05,nan\n", "line 3: P_ac_W = 'nan': must be finite"),
        ("t_s,P_ac_W\n0.0,100\n0.05,\n", "line 3: P_ac_W = '': not a number"),
        (
            "time,P\n0.0,100\n",
            "line 1: header needs the columns t_s and P_ac_W (others are ignored), missing "
            "t_s, P_ac_W; got ['time', 'P']",
        ),
        (
            "t_s,P_ac_W\n0.0,100\n0.5,100\n1.0,100\n",
            "median sample interval 0.5 s: power logs need a rate >= 10 Hz (interval <= 0.1 s)",
        ),
    ],
    ids=["non-monotonic", "nan", "empty-cell", "header", "slow"],
)
def test_malformed_logs(tmp_path, capsys, program, rows, expected):
    (tmp_path / "log.csv").write_text(rows, encoding="utf-8")
    msg = _run(tmp_path, capsys, _doc(program, measured=[{"power_csv": "log.csv"}], targets=[]))
    assert msg == f"measured[0].power_csv = 'log.csv': {tmp_path / 'log.csv'}: {expected}"


def test_missing_files(tmp_path, capsys, program):
    msg = _run(tmp_path, capsys, _doc(program, measured=[{"power_csv": "nope.csv"}], targets=[]))
    assert (
        msg == f"measured[0].power_csv = 'nope.csv': {tmp_path / 'nope.csv'}: power log not found"
    )
    msg = _run(tmp_path, capsys, _doc("missing.yaml"))
    assert msg == f"scenario = 'missing.yaml': file not found at {tmp_path / 'missing.yaml'}"


def test_targets_and_logs_checked_against_the_base(tmp_path, capsys, program, cell):
    msg = _run(
        tmp_path,
        capsys,
        _doc(
            cell,
            [{"key": "robots.*.robot.drive.bus.C_dc_F", "min": 1e-3, "max": 1e-2}],
            targets=[{"quantity": "E_ref_kJ", "robot": "R9", "value": 50}],
        ),
    )
    assert msg == "targets[0].robot = 'R9': unknown robot; allowed: R1, R2, R3, R4"
    msg = _run(
        tmp_path,
        capsys,
        _doc(
            cell,
            [{"key": "robots.*.robot.drive.bus.C_dc_F", "min": 1e-3, "max": 1e-2}],
            targets=[{"quantity": "E_ac_kJ", "value": 50}],
        ),
    )
    assert (
        msg == "targets[0].quantity = 'E_ac_kJ': not a quantity of a welding_cell; allowed: "
        "E_ref_kJ, E_kJ, change_pct, beta_opt"
    )
    msg = _run(
        tmp_path,
        capsys,
        _doc(
            cell,
            [{"key": "robots.*.robot.drive.bus.C_dc_F", "min": 1e-3, "max": 1e-2}],
            targets=[{"quantity": "beta_opt", "robot": "R2", "T_b_s": 3, "value": 0.3}],
        ),
    )
    assert msg == "targets[0].T_b_s = 3.0: the strategies' brake delays are 20, 5, 0.1"
    t = np.arange(0.0, 40.0, 0.02)
    log = _log(tmp_path, "log.csv", t, 1e3 + 0 * t)
    msg = _run(tmp_path, capsys, _doc(program, measured=[{**log, "robot": "R1"}], targets=[]))
    assert msg == "measured[0].robot = 'R1': only used in a welding cell"
    msg = _run(
        tmp_path,
        capsys,
        _doc(
            cell,
            [{"key": "robots.*.robot.drive.bus.C_dc_F", "min": 1e-3, "max": 1e-2}],
            measured=[{**log, "robot": "R1"}],
            targets=[],
        ),
    )
    assert msg == "measured[0].strategy: required for a welding cell (O1-O6, the run the log shows)"


def test_a_shared_key_over_different_values_needs_a_start(tmp_path, capsys, cell):
    doc = _doc(
        cell,
        [{"key": "robots.*.robot.payload.mass_kg", "min": 100, "max": 300}],
        targets=[{"quantity": "E_ref_kJ", "value": 280}],
    )
    msg = _run(tmp_path, capsys, doc)
    assert msg.startswith(
        "parameters[0].key = 'robots.*.robot.payload.mass_kg': the places it names differ ("
    )
    assert msg.endswith("give start: (the one value they will share)")


def test_schema_errors(tmp_path, capsys, program):
    msg = _run(
        tmp_path,
        capsys,
        _doc(program, targets=[{"quantity": "change_pct", "value": -3, "strategy": "O1"}]),
    )
    assert (
        msg == "targets[0].strategy = 'O1': quantity change_pct needs one of O2-O6 "
        "(the change against O1)"
    )
    msg = _run(tmp_path, capsys, _doc(program, targets=[]))
    assert msg == "targets: give at least one target or one measured log (measured:)"
    msg = _run(tmp_path, capsys, _doc(program, parameters=[]))
    assert msg == "parameters: give at least one value to fit ({key, min, max})"
    msg = _run(tmp_path, capsys, {**_doc(program), "fit": {"method": "newton"}})
    assert msg.startswith("fit.method = 'newton': input should be 'least_squares' or 'cma'")
    msg = _run(tmp_path, capsys, {**_doc(program), "parameters": [P_CAB, P_CAB]})
    assert msg == (
        "parameters[1].key = 'robot.drive.P_cab_W': sets robot.drive.P_cab_W, which "
        "parameters[0] sets too"
    )
    msg = _run(tmp_path, capsys, {**_doc(program), "extra": 1})
    assert msg.startswith("extra: unknown key; allowed keys: kind, name, description, scenario")


def test_the_generic_builder_points_to_build_calibration(tmp_path, program):
    from energy_sim import ScenarioError, build, build_calibration, load_scenario

    path = tmp_path / "calib.yaml"
    path.write_text(yaml.safe_dump(_doc(program)), encoding="utf-8")
    scenario = load_scenario(path)
    with pytest.raises(ScenarioError, match=r"build it with energy_sim\.build_calibration"):
        build(scenario)
    assert build_calibration(scenario).parameters[0].start == 254.0
