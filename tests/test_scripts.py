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


def test_random_policy_baseline(repo_root, capsys):
    tool = load_script(repo_root, "random_policy")
    assert tool.main(["--steps", "5", "--seed", "1"]) == 0
    out = capsys.readouterr().out
    assert "WeldingCell-v0, random beta (T_b = 5 s), 5 cycles, seed 1" in out
    assert "cell study: O1 280.233 kJ, O5 263.574 kJ" in out
    assert tool.main(["--env", "axis", "--steps", "5"]) == 0
    assert (
        "CartesianAxis-v0 (trapezoidal), random (T, t1/T), 5 round trips" in capsys.readouterr().out
    )


def test_bench_env_prints_rates_and_verdicts(repo_root, capsys):
    tool = load_script(repo_root, "bench_env")
    argv = ["--steps", "10", "--repeats", "1", "--forward-steps", "1", "--draw-envs", "2"]
    assert tool.main(argv) == 0
    out = capsys.readouterr().out
    assert 'dynamics="forward"' in out and "x real time" in out
    assert "N = 2, variability" in out and "ms per drawn timing" in out
    for case in ("WeldingCell-v0, beta (T_b = 5 s)", "variability per cycle", "closed form"):
        assert case in out
    assert "target 1000" in out and "target 5000" in out and "env overhead" in out
    assert "segment cache" in out and "x faster" in out


def test_bench_cell_runs_and_checks_its_energies(repo_root, capsys, monkeypatch):
    """scripts/bench_cell.py failed for a session unnoticed (its stand-in robot lacked the
    feasibility bounds): a small run, its equality checks printed."""
    import sys

    tool = load_script(repo_root, "bench_cell")
    scenario = str(repo_root / "scenarios" / "welding_cell.yaml")
    monkeypatch.setattr(
        sys, "argv", ["bench_cell", "--scenario", scenario, "--samples", "6", "--naive", "1"]
    )
    tool.main()
    out = capsys.readouterr().out
    assert "6 of 6 periods" in out and "largest beta_opt difference 0.000 %" in out, out


def test_optimiser_reaches_o5_within_one_percent_in_60_cycles(repo_root, tmp_path, capsys):
    pytest.importorskip("optuna")
    tool = load_script(repo_root, "optimise_env")
    png = tmp_path / "curve.png"
    assert tool.main(["--cycles", "60", "--seed", "0", "--png", str(png)]) == 0
    out = capsys.readouterr().out
    # the README's figures (Optuna 5.1, seed 0: within 1 % after 12 cycles, +0.015 % after
    # 60), with room for another Optuna release
    assert "joint: within 1 % of O5 after" in out and "late cycles: 0 of 60" in out
    best = float(out.strip().splitlines()[-3].split()[2])  # the 60th cycle's best so far
    assert best <= 263.574 * 1.001  # O5 of the bundled cell (the line above)
    assert png.stat().st_size > 10_000


def test_rl_example_says_what_it_needs(repo_root, capsys):
    tool = load_script(repo_root, "rl_env")
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        assert tool.main(["--timesteps", "10"]) == 2
        assert 'pip install "energy_sim[rl]"' in capsys.readouterr().err
    else:  # pragma: no cover - the rl extra is not in CI
        pytest.skip("stable-baselines3 installed: the example trains for real")


def test_bench_calibration_runs_and_recovers(repo_root, capsys):
    bench = load_script(repo_root, "bench_calibration")
    assert bench.main(["--seed", "7"]) == 0
    out = capsys.readouterr().out
    assert "recovery: PASS" in out and "synthetic 5-parameter fit:" in out
    assert "with a payload change (MuJoCo re-run)" in out


def test_ppo_example_learns_toward_o5(repo_root, capsys, tmp_path):
    """The PPO example on the batched env (needs PyTorch, not in the test extra: skipped
    in CI): a short run prints its gap to O5 and draws its learning curve."""
    pytest.importorskip("torch")
    tool = load_script(repo_root, "ppo_vector_env")
    png = tmp_path / "curve.png"
    args = ["--num-envs", "16", "--cycles", "2048", "--rollout", "16", "--eval-every", "2"]
    assert tool.main([*args, "--png", str(png)]) == 0
    out = capsys.readouterr().out
    assert "gap to O5" in out and "of O5's saving over O1" in out and png.stat().st_size > 10_000
