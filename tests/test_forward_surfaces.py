"""The forward mode in the surfaces users touch: WeldingCell-v0 and rerun recordings.

On the bundled cell with shortened programs (tests/test_cell_forward.py): the
environment's reward is minus the energy of the cycle simulated forward, its
parts sum to it exactly and split the forward trace at the period's phases; a
recording of a forward run holds the simulated traces and the tracking error
bit for bit. Also: mujoco.batch in a forked process (the background recording,
AsyncVectorEnv workers) does not hang.
"""

from __future__ import annotations

import copy
import gc
import multiprocessing
import subprocess
import sys
import warnings

import numpy as np
import pytest
import rerun as rr
import yaml
from conftest import cli_keeping_results
from gymnasium.utils.env_checker import check_env
from test_cell_forward import shortened
from test_report_rerun import Recording

from energy_sim.cell.forward import CellForward
from energy_sim.cli import main
from energy_sim.dynamics.inverse import InverseDynamics
from energy_sim.envs.welding_cell import ROBOT_PARTS, WeldingCellEnv
from energy_sim.exceptions import ParameterError
from energy_sim.report.rerun import Recorded, record_robot
from energy_sim.report.rerun_summary import robot_summary
from energy_sim.scenario import build, build_cell, load_scenario


def _write(path, data: dict, **keys):
    path.write_text(yaml.safe_dump(dict(data, **keys)))
    return path


@pytest.fixture(scope="module")
def bundled(repo_root) -> dict:
    return yaml.safe_load((repo_root / "scenarios" / "welding_cell.yaml").read_text())


@pytest.fixture(scope="module")
def two_robot_forward(bundled, tmp_path_factory):
    """R2 and R4 of the bundled cell, programs shortened, ``dynamics: forward``."""
    path = tmp_path_factory.mktemp("fwd_env") / "two_robots.yaml"
    return _write(path, shortened(bundled, ("R2", "R4")), dynamics="forward")


@pytest.fixture(scope="module")
def fwd_env(two_robot_forward):
    env = WeldingCellEnv(str(two_robot_forward), brake_delay="action")
    env.reset(seed=0)
    return env


# --- WeldingCell-v0 with dynamics="forward" -------------------------------------------


def test_dynamics_follows_the_scenario_and_can_be_chosen(two_robot_forward, fwd_env, repo_root):
    assert fwd_env.dynamics == "forward"
    assert WeldingCellEnv(str(two_robot_forward), dynamics="inverse").dynamics == "inverse"
    assert WeldingCellEnv().dynamics == "inverse"  # the bundled cell: dynamics inverse
    with pytest.raises(ParameterError, match="dynamics = 'stepped': must be 'inverse' or"):
        WeldingCellEnv(str(two_robot_forward), dynamics="stepped")


def test_reward_is_minus_the_forward_cycle_energy(fwd_env, two_robot_forward):
    env = fwd_env
    cell = env.cell
    beta = [max(b, 0.5 * (1 + b)) for b in cell.timing.beta_min]  # scaled, on time
    T_b = [5.0, 0.1]
    _, reward, terminated, truncated, info = env.step(env.action_for(beta, T_b))
    # an independent forward run of the same cycle
    setup = build_cell(load_scenario(two_robot_forward))
    runs = CellForward(cell, setup.forward, setup.dt_s, setup.placements).run(info["beta"], T_b)
    E_kJ = np.array([r.E_J for r in runs]) / 1000.0
    assert reward == pytest.approx(-E_kJ.sum(), rel=1e-12)
    np.testing.assert_allclose(info["energy_kJ"], E_kJ, rtol=1e-12)
    np.testing.assert_allclose(info["ledger_J"]["E_ac_J"], E_kJ * 1000.0, rtol=0)
    # the parts sum to the reward exactly and are the forward trace's phases
    parts = info["reward_parts_kJ"]
    total = sum(float(x) for p in ROBOT_PARTS for x in parts[p]) + parts["late_penalty"]
    assert total == reward
    for k, run in enumerate(runs):
        inverse = cell.robots[k].energy(info["beta"][k], T_b[k], cell.timing)
        t, P = run.trace.t, run.trace.P_ac * run.trace.dt
        t_o = cell.robots[k].timing.t_o_s
        hold = (t >= inverse.t_prog_end_s) & (t < inverse.t_close_s)
        assert -parts["program"][k] * 1e3 == pytest.approx(P[t < t_o].sum(), rel=1e-9)
        assert -parts["hold"][k] * 1e3 == pytest.approx(P[hold].sum(), rel=1e-9)
        assert -parts["brakes_closed"][k] * 1e3 == pytest.approx(
            P[t >= inverse.t_close_s].sum(), rel=1e-9
        )
        assert inverse.t_close_s < inverse.period_s  # T_b = 5 s and 0.1 s: they close
    # the forward cycle agrees with the inverse mode (tests/test_cell_forward.py)
    np.testing.assert_allclose(info["E_inverse_kJ"], [r.E_inverse_J / 1e3 for r in runs])
    np.testing.assert_allclose(info["energy_kJ"], info["E_inverse_kJ"], rtol=1e-3)
    assert info["dynamics"] == "forward" and not info["cycle_time_violation"]
    assert info["max_error_rad"].shape == (2, 6) and np.all(info["max_error_rad"] < 1e-5)
    assert np.all(info["rms_error_rad"] <= info["max_error_rad"])
    assert info["saturation_s"].shape == (2, 6) and not terminated and not truncated


def test_a_beta_below_beta_min_is_raised_to_it(two_robot_forward):
    # only with allow_late: the default action range starts at β_min (on time)
    env = WeldingCellEnv(str(two_robot_forward), brake_delay="action", allow_late=True)
    env.reset(seed=0)
    beta_min = np.asarray(env.cell.timing.beta_min)
    low = 0.5 * beta_min
    _, reward, _, _, info = env.step(env.action_for(low, [5.0, 5.0]))
    np.testing.assert_array_equal(info["beta"], beta_min)
    assert info["beta_raised"].tolist() == [True, True] and not info["action_clipped"]
    assert not info["cycle_time_violation"] and np.isfinite(reward)
    # every action of the Box is valid, also when invalid actions raise (Gymnasium's rule)
    strict = WeldingCellEnv(
        str(two_robot_forward), brake_delay=5.0, invalid_action="raise", allow_late=True
    )
    strict.reset(seed=0)
    _, _, _, _, info = strict.step(strict.action_for(low))
    assert info["beta_raised"].tolist() == [True, True]
    with pytest.raises(ParameterError, match="beta"):
        strict.step(np.array([2.0, 0.0], dtype=np.float32))  # outside the Box
    # beta_min itself, whose action may decode an ulp low, is on time and not flagged
    _, _, _, _, info = strict.step(strict.action_for(beta_min))
    assert info["beta_raised"].tolist() == [False, False] and not info["action_clipped"]
    np.testing.assert_allclose(info["beta"], beta_min, rtol=1e-15)


def test_check_env_and_determinism(two_robot_forward):
    for kwargs in ({"brake_delay": "action"}, {"invalid_action": "raise"}):
        env = WeldingCellEnv(str(two_robot_forward), **kwargs)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env, skip_render_check=True)
    a = np.array([0.3, -0.2, 0.5, -0.9], dtype=np.float32)
    results = []
    for _ in range(2):
        e = WeldingCellEnv(str(two_robot_forward), brake_delay="action")
        obs0, _ = e.reset(seed=7)
        obs, reward, *_, info = e.step(a)
        results.append((obs0, obs, reward, info["energy_kJ"], info["max_error_rad"]))
    for x, y in zip(*results, strict=True):
        np.testing.assert_array_equal(x, y)


# --- rerun recordings of forward runs ---------------------------------------------------


def test_a_forward_cell_whose_o1_saturates_is_refused(
    two_robot_forward, tmp_path, capsys, monkeypatch
):
    """The CLI checks the forward O1 cycle's saturation time (forced here: the bundled
    robots saturate ~6 ms); allowed, the forward runs are marked feasible: false."""
    import json

    from energy_sim.robot import feasibility

    real = feasibility.forward_excess

    def saturating(tracking):  # every run: A1 at its peak torque for 1 s
        return feasibility.Excess("saturation", 0, float("nan"), 1.0, 0.02)

    monkeypatch.setattr(feasibility, "forward_excess", saturating)
    out = tmp_path / "out"
    data = yaml.safe_load(two_robot_forward.read_text())  # shortened: allow_infeasible
    # the programs cut short leave the motor limits (the inverse check): skip that one
    monkeypatch.setattr(feasibility, "worst_excess", lambda *a, **k: None)
    monkeypatch.setattr("energy_sim.cell.period.worst_excess", lambda *a, **k: None)
    strict = _write(tmp_path / "strict.yaml", data, allow_infeasible=False)
    assert main([str(strict), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "robot R2: the program needs more than the motors give: A1" in err[0]
    assert "peak torque for 1.000 s of the forward run" in err[0] and not out.exists()
    assert main([str(two_robot_forward), "--out", str(out), "--quiet"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert not any(r["feasible"] for b in res["forward"].values() for r in b["robots"].values())
    assert "R2 O1 forward: INFEASIBLE" in (out / "report.txt").read_text()
    monkeypatch.setattr(feasibility, "forward_excess", real)


def test_cell_forward_cli_results_and_recording(bundled, tmp_path):
    """One forward run of the command line (~20 s; one test, so that it runs once on one
    worker), checked three ways: results.json's feasible flags, the recording's series
    bit for bit against the run that wrote them, the recording's blueprint and summary."""
    scenario = _write(tmp_path / "short_fwd.yaml", shortened(bundled), dynamics="forward")
    rrd = tmp_path / "cell.rrd"
    args = [str(scenario), "--out", str(tmp_path / "out"), "--rerun", str(rrd), "--rerun-full"]
    rc, kept = cli_keeping_results(args)
    assert rc == 0
    ((setup, study),) = kept
    recording = Recording(rrd)
    _check_forward_feasible_flags(tmp_path / "out" / "results.json")
    for strategy, k in (("O1", 0), ("O6", 1), ("O6", 3)):
        _check_recording_holds_the_forward_run(recording, setup, study, strategy, k)
    _check_blueprint_and_summary(recording, study)


def _check_forward_feasible_flags(results_json) -> None:
    """results.json's forward block says per strategy and robot whether the run kept the
    limits (the inverse mode's, and the servo at the peak torque at most 0.02 s)."""
    import json

    res = json.loads(results_json.read_text())
    for name, block in res["forward"].items():
        for robot, r in block["robots"].items():
            sat = max(r["tracking"]["saturation_s"].values())
            inverse = res["robots"][robot]["feasible"][name]
            assert r["feasible"] is (inverse and sat <= 0.02), (name, robot, sat)


def _check_recording_holds_the_forward_run(recording, setup, study, strategy, k) -> None:
    run = study.forward[strategy][k]
    name = setup.cell.robots[k].name
    base = f"cell/{strategy}_forward/{name}"
    stamps, P_ac = recording.scalars(f"{base}/P_ac")
    np.testing.assert_array_equal(stamps, np.round(run.trace.t * 1e9).astype(np.int64))
    np.testing.assert_array_equal(P_ac, run.trace.P_ac)
    _, tau = recording.scalars(f"{base}/A2/tau_m")
    np.testing.assert_array_equal(tau, run.trace.tau_m[:, 1])
    n = len(run.trace.t)
    for axis in (1, 3):
        _, error = recording.scalars(f"{base}/A{axis}/q_error")
        np.testing.assert_array_equal(error, run.motion.q[:n, axis - 1] - run.q_ref[:n, axis - 1])
    style = recording.style(f"{base}/A3/q_error")
    assert style["unit"] == ["rad"] and style["column"] == ["A3_q_error_rad"]
    assert style["SeriesLines:names"] == [f"{name} A3 q_error [rad]"]
    # the inverse run of the strategy stays beside it
    _, inverse = recording.scalars(f"cell/{strategy}/{name}/P_ac")
    assert len(inverse) != len(P_ac) or not np.array_equal(inverse, P_ac)


def _check_blueprint_and_summary(recording, study) -> None:
    runs = ["O1", "O1_forward", "O6", "O6_forward", "O7", "O7_forward"]
    assert sorted(recording.tabs()) == [*runs, "compare"]
    views = recording.views()
    kind, _, contents = views["O6_forward tracking error [rad]"]
    assert kind == "TimeSeries" and "cell/O6_forward/R2/A2/q_error" in contents
    assert "O6 tracking error [rad]" not in views  # the inverse run has no tracking error
    assert "cell/O6_forward/P_ac" in views["cell P_ac of every run [W]"][2]
    (text,) = recording.style("cell/summary")["TextDocument:text"]
    assert "| O6_forward | 0.1 |" in text
    E = sum(r.E_J for r in study.forward["O6"]) / 1e3
    assert f"{E:.2f}" in text


def test_robot_program_forward_recording(repo_root, tmp_path):
    setup = build(load_scenario(repo_root / "scenarios" / "kr210_pick_and_place.yaml"))
    run = setup.run()
    assert run.dynamics == "forward" and run.q_ref is not None
    path = tmp_path / "robot.rrd"
    rec = rr.RecordingStream("energy_sim_test")
    rec.save(path)
    recorded = record_robot(rec, setup, run, full=True)
    rec.flush()
    rec.disconnect()
    assert recorded == Recorded("robot_program", "robot", forward=("robot",))
    recording = Recording(path)
    n = len(run.trace.t)
    stamps, error = recording.scalars("robot/A2/q_error")
    np.testing.assert_array_equal(stamps, np.round(run.trace.t * 1e9).astype(np.int64))
    np.testing.assert_array_equal(error, run.motion.q[:n, 1] - run.q_ref[:n, 1])
    assert "tracking error [rad]" in recording.views()
    summary = robot_summary(run, "robot")
    assert "Simulated forward (coupled loop" in summary and "| A6 |" in summary


# --- mujoco.batch in a forked process -------------------------------------------------


def _child(inv: InverseDynamics, q, send, twin) -> None:
    other = InverseDynamics(inv.model, chunk=8)
    other.gravity(q)  # a batch made here works
    del other, twin  # an inherited batch freed here (a shallow copy's): not joined
    gc.collect()
    send.send((inv.gravity(q), inv.split(q, q, q).tau_I))


def test_inverse_dynamics_in_a_forked_process(repo_root):
    """mujoco.batch's threads do not survive fork: the child evaluates serially, bit-identically."""
    import mujoco

    from energy_sim.paths import mjcf_path

    model = mujoco.MjModel.from_xml_path(str(mjcf_path("kr210", "kr210.xml")))
    inv = InverseDynamics(model, chunk=64)
    q = np.random.default_rng(3).uniform(-1.0, 1.0, (200, model.nq))
    expected = (inv.gravity(q), inv.split(q, q, q).tau_I)  # the pool has run
    original = InverseDynamics(model, chunk=16)
    original.gravity(q)
    twin = copy.copy(original)  # shares the batch; the original is gone before the fork
    del original
    gc.collect()
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(inv, q, send, twin))
    del twin
    child.start()
    got = receive.recv() if receive.poll(60) else None
    child.join(30)
    if child.is_alive():
        child.kill()
    assert got is not None, "the forked process hung in mujoco.batch"
    assert child.exitcode == 0
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a, b)


def test_forward_env_in_an_async_vector_env(fwd_env, two_robot_forward):
    """Forked workers share the parent's built cell (and its mujoco.batch): no hang."""
    import gymnasium as gym

    from energy_sim.envs import WELDING_CELL_ID

    single = WeldingCellEnv(str(two_robot_forward))  # the parent has built and stepped it
    single.reset(seed=0)
    a = np.array([0.2, -0.4], dtype=np.float32)
    _, expected, *_ = single.step(a)
    path = str(two_robot_forward)
    venv = gym.vector.AsyncVectorEnv(
        [lambda: gym.make(WELDING_CELL_ID, scenario=path) for _ in range(2)],
        context="fork",
    )
    try:
        venv.reset(seed=[0, 1])
        venv.step_async(np.stack([a, a]))
        _, rewards, _, _, infos = venv.step_wait(timeout=120)  # a hang fails here
        np.testing.assert_array_equal(rewards, [expected, expected])
        assert list(infos["dynamics"]) == ["forward", "forward"]
    finally:
        venv.close()


def test_a_forked_child_that_exits_normally_ends(repo_root):
    """Interpreter shutdown in a plain os.fork child does not free (join) inherited batches."""
    code = (
        "import os, sys, numpy as np, mujoco\n"
        "from energy_sim.dynamics.inverse import InverseDynamics\n"
        "from energy_sim.paths import mjcf_path\n"
        "m = mujoco.MjModel.from_xml_path(str(mjcf_path('kr210', 'kr210.xml')))\n"
        "inv = InverseDynamics(m, chunk=32)\n"
        "inv.gravity(np.zeros((40, m.nq)))\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    inv.gravity(np.zeros((40, m.nq)))\n"
        "    sys.exit(0)\n"
        "_, status = os.waitpid(pid, 0)\n"
        "print('child status', os.waitstatus_to_exitcode(status))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=repo_root
    )
    assert done.returncode == 0, done.stderr
    assert "child status 0" in done.stdout
