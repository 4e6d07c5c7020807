"""The user-facing scripts in scripts/: model export and measured state-log timings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import load_script

from energy_sim.io.state_log import write_state_log


def test_export_models_from_the_cell_scenario(repo_root, tmp_path):
    export = load_script(repo_root, "export_models")
    out = tmp_path / "export"
    scenario = repo_root / "scenarios" / "welding_cell.yaml"
    assert export.main([str(out), "--scenario", str(scenario)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["R1.xml", "R2.xml", "R3.xml", "R4.xml", "cell.xml"]
    cell = mujoco.MjModel.from_xml_path(str(out / "cell.xml"))
    assert cell.nu == 24 and cell.ntendon == 4  # four robots, four balancers
    r2 = mujoco.MjModel.from_xml_path(str(out / "R2.xml"))
    tool = mujoco.mj_name2id(r2, mujoco.mjtObj.mjOBJ_BODY, "tool")
    assert r2.body_mass[tool] == pytest.approx(210.0)  # R2's payload from the scenario


def test_state_log_timings(repo_root, tmp_path, capsys):
    tool = load_script(repo_root, "state_log_timings")
    t = np.arange(0, 10.0, 0.5)
    run = t < 8.0
    home = ~run
    stopped = home | ((t >= 2.0) & (t < 3.5)) | ((t >= 5.0) & (t < 6.0))
    path = write_state_log(tmp_path / "log.csv", t, run, home, stopped)
    assert tool.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "t_c = 8.000 s" in out and "t_h = 2.000 s" in out and "1.500, 1.000" in out
    bad = tmp_path / "bad.csv"
    bad.write_text("time,APPL_RUN\n")
    assert tool.main([str(bad)]) == 2
    assert "header must be time_s,APPL_RUN,IN_HOME,STOPPED" in capsys.readouterr().err


def test_bench_calibration_runs_and_recovers(repo_root, capsys):
    bench = load_script(repo_root, "bench_calibration")
    assert bench.main(["--seed", "7"]) == 0
    out = capsys.readouterr().out
    assert "recovery: PASS" in out and "synthetic 5-parameter fit:" in out
    assert "with a payload change (MuJoCo re-run)" in out
