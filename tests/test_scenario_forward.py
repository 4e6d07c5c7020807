"""The forward-mode keys of robot-program and cell scenarios, and the CLI in forward mode."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from energy_sim.cli import main
from energy_sim.dynamics.servo import ServoParams
from energy_sim.robot.forward import ForwardSettings
from energy_sim.scenario import build_robot, load_scenario

PAYLOAD = {"mass_kg": 120.0, "com_m": [0.0, 0.0, 0.3], "inertia_kg_m2": [4.0, 5.0, 3.0]}


@pytest.fixture(scope="module")
def short_program(repo_root):
    """The bundled robot program cut to two spots, with a pick after the first."""
    data = yaml.safe_load((repo_root / "scenarios" / "kr210_spot_welding.yaml").read_text())
    steps = data["program"]["steps"]
    data["program"]["steps"] = [
        *steps[:3],
        {"type": "payload", **PAYLOAD},
        *steps[3:5],
        *steps[-3:],
    ]
    data["hold_until_s"] = 9.0
    return data


def write(tmp_path, data, name="s.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_forward_keys_build_the_settings(tmp_path, short_program):
    data = dict(short_program, dynamics="forward", servo={"bandwidth_hz": 6.0})
    setup = build_robot(load_scenario(write(tmp_path, data)))
    assert setup.forward == ForwardSettings(ServoParams(6.0, 1.0), "coupled")
    inverse = build_robot(load_scenario(write(tmp_path, short_program, "i.yaml")))
    assert inverse.forward is None


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            {"servo": {"bandwidth_hz": 5.0}},
            "servo: only used with dynamics: forward; set dynamics: forward or remove the key",
        ),
        (
            {"forward_loop": "recorded"},
            "forward_loop: only used with dynamics: forward",
        ),
        ({"dynamics": "backward"}, "dynamics = 'backward': input should be 'inverse' or 'forward'"),
        (
            {"dynamics": "forward", "dt_s": 0.01},
            "dt_s = 0.01 s: the forward mode integrates at dt_s, which must be <= 0.005 s",
        ),
        (
            {"dynamics": "forward", "servo": {"bandwidth_hz": 0.0}},
            "servo.bandwidth_hz = 0.0 Hz: must be in [0.1, 100]",
        ),
        (
            {"dynamics": "forward", "servo": {"gain": 1.0}},
            "servo.gain: unknown key; allowed keys: bandwidth_hz, damping_ratio",
        ),
        (
            {"dynamics": "forward", "forward_loop": "fast"},
            "forward_loop = 'fast': input should be 'coupled', 'recorded' or 'chunked'",
        ),
        (
            {"dynamics": "forward", "dt_s": 0.005, "servo": {"bandwidth_hz": 100.0}},
            "servo: the discrete position loop is unstable at the physics step 0.005 s",
        ),
    ],
)
def test_bad_forward_keys_exit_2(tmp_path, short_program, capsys, edit, message):
    path = write(tmp_path, dict(short_program, **edit))
    assert main([str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_a_payload_step_in_the_wrong_place_exits_2(tmp_path, short_program, capsys):
    data = yaml.safe_load(yaml.safe_dump(short_program))
    data["program"]["steps"].insert(1, {"type": "payload", **PAYLOAD})  # right after a move
    assert main([str(write(tmp_path, data)), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "program.steps[1]: a payload step must directly follow a standstill" in err, err


@pytest.mark.parametrize("dynamics", ["inverse", "forward"])
def test_cli_runs_a_program_with_a_pick(tmp_path, short_program, capsys, dynamics):
    data = dict(short_program, dynamics=dynamics)
    out = tmp_path / "out"
    assert main([str(write(tmp_path, data)), "--out", str(out), "--quiet"]) == 0
    text = (out / "report.txt").read_text()
    res = json.loads((out / "results.json").read_text())
    if dynamics == "inverse":
        assert "tracking" not in res and "Forward simulation" not in text
        return
    assert res["dynamics"] == "forward"
    tr = res["tracking"]
    assert tr["loop"] == "coupled" and tr["timestep_s"] == pytest.approx(1e-3)
    assert set(tr["max_error_rad"]) == {"A1", "A2", "A3", "A4", "A5", "A6"}
    assert abs(tr["energy_deviation_pct"]) < 0.1
    assert max(tr["torque_deviation_pct"].values()) < 0.1
    assert "Forward simulation (MuJoCo step 1.000 ms, servo 10 Hz" in text
    assert "torque saturation [s]" in text and "max tracking error [mrad]" in text
    assert res["energy_J"]["E_ac_J"] == pytest.approx(tr["E_forward_J"], rel=1e-12)


def test_bundled_pick_and_place_runs_forward(repo_root, tmp_path):
    path = repo_root / "scenarios" / "kr210_pick_and_place.yaml"
    setup = build_robot(load_scenario(path))
    assert setup.forward == ForwardSettings()
    run = setup.run()
    p = run.plan
    assert [m.mass_kg for m in p.payloads] == [170.0, 70.0]
    assert [t for t, _ in p.payload_changes()] == [
        s.t_end for s in p.segments if s.kind == "standstill"
    ]
    tr = run.tracking
    assert abs(tr.energy_deviation_pct) < 0.1 and np.all(tr.torque_deviation_pct < 0.1)
    assert np.all(tr.saturation_s == 0.0) and np.all(tr.max_error_rad < 1e-5)
