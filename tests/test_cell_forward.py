"""The bundled welding cell run forward on shortened programs: cross-validation and loops."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from energy_sim.cell.forward import CellForward, forward_axis_columns
from energy_sim.cli import main
from energy_sim.exceptions import ParameterError
from energy_sim.scenario import build_cell, load_scenario


def shortened(data: dict, robots=("R1", "R2", "R3", "R4")) -> dict:
    """The bundled cell with each program cut to its first move pair and its move home.

    R1's cut program needs 100.3 % of its A1 motor's peak torque (its last move, from
    the first spot to the last, is longer than any of the bundled program's): allowed
    and marked (``allow_infeasible``), as these tests are about other things."""
    data = dict(data, robots={k: data["robots"][k] for k in robots}, allow_infeasible=True)
    for r in data["robots"].values():
        steps = r["program"]["steps"]
        r["program"]["steps"] = steps[:3] + steps[-3:]  # ..., ptp last, standstill, home
    return data


@pytest.fixture(scope="module")
def short_yaml(repo_root, tmp_path_factory):
    data = yaml.safe_load((repo_root / "scenarios" / "welding_cell.yaml").read_text())
    path = tmp_path_factory.mktemp("cell") / "short_cell.yaml"
    path.write_text(yaml.safe_dump(shortened(data)))
    return path


@pytest.fixture(scope="module")
def setup(short_yaml):
    return build_cell(load_scenario(short_yaml))


@pytest.fixture(scope="module")
def forward(setup, short_yaml):
    return CellForward(setup.cell, placements=load_scenario(short_yaml).spec.placements())


def scaled_betas(cell) -> list[float]:
    """One β per robot inside β_valid, below 1 where the robot has slack."""
    return [max(b, 0.5 * (1 + b)) for b in cell.timing.beta_min]


@pytest.mark.parametrize("which", ["beta=1", "scaled"])
def test_cross_validation_against_the_inverse_mode(setup, forward, which):
    """Meike (11) <= 3 % per axis, cycle energy within 1 % (the issue's bounds): far inside."""
    cell = setup.cell
    R = len(cell.robots)
    betas = [1.0] * R if which == "beta=1" else scaled_betas(cell)
    runs = forward.run(betas, [5.0] * R, loop="recorded")
    assert [r.beta for r in runs] == pytest.approx(betas)
    for k, run in enumerate(runs):
        tr = run.tracking
        inverse = cell.robots[k].energy(betas[k], 5.0, cell.timing)
        assert run.E_inverse_J == inverse.E_J
        assert np.all(tr.torque_deviation_pct <= 0.1), (run.name, tr.torque_deviation_pct)
        assert abs(run.E_J - inverse.E_J) <= 1e-3 * inverse.E_J, (run.name, run.E_J, inverse.E_J)
        # the calibrated cell's A1 (viscous friction 1-2 kN m s/rad, docs/calibration.md)
        # touches the motor's peak torque for a few ms in its fastest swing
        assert np.all(tr.saturation_s <= 0.01) and np.all(tr.max_error_rad < 1e-5)
        assert run.ledger.relative_residual < 1e-9
        assert run.trace.duration_s == pytest.approx(cell.timing.t_gc_s + cell.timing.t_t_s)
    E_f, E_i = sum(r.E_J for r in runs), sum(r.E_inverse_J for r in runs)
    assert abs(E_f - E_i) <= 1e-3 * E_i


def test_coupled_and_recorded_cells_agree(setup, forward):
    R = len(setup.cell.robots)
    betas, T_b = scaled_betas(setup.cell), [0.1, 5.0, 20.0, 0.1][:R]
    coupled = forward.run(betas, T_b, loop="coupled")
    recorded = forward.run(betas, T_b, loop="recorded")
    for a, b in zip(coupled, recorded, strict=True):
        assert a.E_J == pytest.approx(b.E_J, rel=1e-9)
        assert np.array_equal(a.trace.P_ac, b.trace.P_ac)
        assert a.tracking.loop == "coupled" and b.tracking.loop == "recorded"


def test_the_chunked_loop_is_the_coupled_loop(setup, forward):
    """The composed model stepped by rollout in chunks, the drive bank over every step of
    each chunk: the coupled loop's traces and motions bit for bit."""
    R = len(setup.cell.robots)
    betas, T_b = scaled_betas(setup.cell), [0.1, 5.0, 20.0, 0.1][:R]
    coupled = forward.run(betas, T_b, loop="coupled")
    chunked = forward.run(betas, T_b, loop="chunked")
    for a, b in zip(coupled, chunked, strict=True):
        assert b.tracking.loop == "chunked" and b.E_J == a.E_J
        assert np.array_equal(b.trace.P_ac, a.trace.P_ac)
        assert np.array_equal(b.motion.q, a.motion.q) and np.array_equal(b.tau_m, a.tau_m)


def test_the_split_chunked_loop_gives_the_coupled_energies(setup, short_yaml, forward):
    """One 6-dof model per robot, stepped in chunks on all cores, the drive over every
    step of each chunk: the coupled loop's energies to 1e-9 (measured ~2e-10), its
    motions to the constraint solver's tolerance."""
    R = len(setup.cell.robots)
    split = CellForward(
        setup.cell, placements=load_scenario(short_yaml).spec.placements(), mechanics="split"
    )
    betas, T_b = scaled_betas(setup.cell), [0.1, 5.0, 20.0, 0.1][:R]
    coupled = forward.run(betas, T_b, loop="coupled")
    chunked = split.run(betas, T_b, loop="chunked")
    for a, b in zip(coupled, chunked, strict=True):
        assert b.tracking.loop == "chunked"
        assert b.E_J == pytest.approx(a.E_J, rel=1e-9)
        for f in ("E_mech_net_J", "E_Cu_J", "E_D_J", "E_br_J"):
            assert getattr(b.ledger, f) == pytest.approx(getattr(a.ledger, f), rel=1e-8, abs=1e-6)
        np.testing.assert_allclose(b.motion.q, a.motion.q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.tau_m, a.tau_m, rtol=0, atol=1e-5)
        assert np.array_equal(b.trace.gamma_br, a.trace.gamma_br)
    assert len(split.split_models()) == R and split.split_models()[0].model.nv == 6
    with pytest.raises(ParameterError, match="mechanics = 'both': must be 'composed' or"):
        CellForward(setup.cell, mechanics="both")


def test_chunks_of_any_size_and_thread_counts_agree(setup, forward):
    """The split rollout is deterministic: one thread or several give the same bits;
    other chunk sizes (warm starts rebuilt at the cuts) agree to the solver's tolerance."""
    from energy_sim.dynamics.forward import split_rollout_record
    from energy_sim.dynamics.servo import servo_ctrl

    models = forward.split_models()
    N = len(forward.t) - 1
    ctrls, q0 = [], []
    for k, (robot, m) in enumerate(zip(setup.cell.robots, models, strict=True)):
        _, ref = forward.reference(k, 1.0)  # the period at β = 1, as a run plans it
        c = np.zeros((N + 1, m.model.nu))
        c[:, m.axes.actuator[0]] = servo_ctrl(
            ref.tau_ff, ref.motion.q, ref.v, forward.servo.gains[k], robot.robot.gear
        )
        ctrls.append(c)
        q0.append(ref.motion.q[0])
    q0 = np.array(q0)
    args = ([m.model for m in models], [m.axes for m in models], ctrls, q0)
    one = split_rollout_record(*args, nthread=1, chunk_steps=500)
    two = split_rollout_record(*args, nthread=2, chunk_steps=500)
    assert np.array_equal(one.q, two.q) and np.array_equal(one.tau_m, two.tau_m)
    other = split_rollout_record(*args, nthread=2, chunk_steps=N)
    np.testing.assert_allclose(other.q, one.q, rtol=0, atol=1e-10)
    with pytest.raises(ParameterError, match="chunk_steps = 0: must be an integer >= 1"):
        split_rollout_record(*args, chunk_steps=0)


def test_robots_in_the_composed_cell_move_as_if_alone(setup, forward):
    """No contact, independent trees: each robot in the cell = the same robot run alone."""
    from energy_sim.robot.forward import run_program_forward

    cell = setup.cell
    betas = scaled_betas(cell)
    runs = forward.run(betas, [5.0] * len(betas), loop="recorded")
    period = cell.timing.t_gc_s + cell.timing.t_t_s
    for k in (1, 3):
        robot = cell.robots[k]
        alone = run_program_forward(
            robot.robot, robot.program, 1e-3, hold_until_s=period, home_override=betas[k]
        )
        np.testing.assert_allclose(runs[k].motion.q, alone.motion.q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(runs[k].tau_m, alone.motor.tau_m, rtol=0, atol=1e-6)


def test_a_period_in_the_forbidden_zone_is_refused(setup, forward):
    cell = setup.cell
    k = int(np.argmin(cell.timing.beta_min))
    betas = [1.0] * len(cell.robots)
    betas[k] = 0.5 * cell.timing.beta_min[k]
    with pytest.raises(ParameterError, match=r"forbidden zone.*needs every robot's period"):
        forward.run(betas, [5.0] * len(betas))


def test_forward_trace_columns(setup, forward):
    run = forward.run([1.0] * len(setup.cell.robots), [5.0] * len(setup.cell.robots))[0]
    cols = forward_axis_columns(setup.cell, 0, run)
    G = setup.cell.robots[0].robot.gear
    on = run.trace.gamma_br == 1
    recon = (cols["tau_I_Nm"] + cols["tau_g_Nm"] + cols["f_Nm"]) / G  # Meike (5a)
    np.testing.assert_allclose(recon[on], cols["tau_m_Nm"][on], rtol=1e-9, atol=1e-9)


def test_cli_runs_the_cell_forward(short_yaml, tmp_path, capsys):
    data = yaml.safe_load(short_yaml.read_text())
    data.update(dynamics="forward", forward_loop="recorded", servo={"bandwidth_hz": 8.0})
    path = tmp_path / "fwd.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "Forward simulation (MuJoCo step 1.000 ms, servo 8 Hz" in text
    res = json.loads((out / "results.json").read_text())
    assert res["dynamics"] == "forward" and sorted(res["forward"]) == [f"O{i}" for i in range(1, 8)]
    for name, strat in res["forward"].items():
        cell = strat["cell"]
        assert abs(cell["energy_deviation_pct"]) < 0.1, name
        assert cell["E_inverse_kJ"] == pytest.approx(res["cell"]["E_kJ"][name], rel=1e-12)
        for robot in strat["robots"].values():
            assert robot["tracking"]["servo"] == {"bandwidth_hz": 8.0, "damping_ratio": 1.0}
            assert max(robot["tracking"]["torque_deviation_pct"].values()) < 0.1
    assert (out / "trace_R1_O6_forward.parquet").is_file()


def test_an_unstable_cell_servo_exits_2(short_yaml, tmp_path, capsys):
    data = yaml.safe_load(short_yaml.read_text())
    data.update(dynamics="forward", dt_s=0.005, servo={"bandwidth_hz": 100.0})
    path = tmp_path / "unstable.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main([str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: servo: robot R1: the discrete position loop is unstable" in err, err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


def test_payload_changes_in_a_cell_program(repo_root, setup):
    """A pick at R2's first standstill and a lighter load set before its move home:
    the β identity (fast period) still equals re-planning and re-splitting, and the
    composed forward run (model edits per robot prefix) agrees with the inverse mode."""
    from energy_sim.cell import Cell, CellRobot
    from energy_sim.motion.program import ProgramSpec

    spec = load_scenario(repo_root / "scenarios" / "welding_cell.yaml").spec
    r2 = spec.robots["R2"]
    prog = r2.program.model_dump()
    steps = list(prog["steps"][:3]) + list(prog["steps"][-3:])
    part = {"type": "payload", "mass_kg": 60.0, "com_m": [0, 0, 0.3], "inertia_kg_m2": [2, 2, 1]}
    light = {"type": "payload", "mass_kg": 30.0, "com_m": [0, 0, 0.2], "inertia_kg_m2": [1, 1, 1]}
    prog["steps"] = [*steps[:2], part, *steps[2:5], light, steps[5]]
    robot = CellRobot("R2", r2.robot, ProgramSpec.from_dict(prog), spec.dt_s, spec.standstill_dt_s)
    assert [s.payload for s in robot.plan.segments] == [0, 0, 1, 1, 1, 2]  # home: light
    cell = Cell([setup.cell.robots[0], robot], spec.transfer_time_s)
    tm = cell.timing
    for beta in (1.0, 0.6):
        fast = robot.energy(beta, 5.0, tm).E_J
        assert fast == pytest.approx(robot.period_direct(beta, 5.0, tm).E_J, rel=1e-9), beta
    runs = CellForward(cell).run([1.0, 0.6], [5.0, 5.0])
    for run in runs:
        assert abs(run.tracking.energy_deviation_pct) < 0.1, run.name
        assert np.all(run.tracking.torque_deviation_pct <= 0.1), run.name
        assert np.all(run.tracking.max_error_rad < 1e-5), run.name
    assert np.array_equal(np.unique(runs[1].piece), [0, 1, 2])


def test_the_coupled_loop_runs_the_same_inside_an_environment(setup, forward):
    """An environment's step() advancing the loop by chunks sees the same physics steps."""
    from energy_sim.drive.recorder import RecordingBank
    from energy_sim.dynamics.forward import ForwardLoop
    from energy_sim.dynamics.servo import servo_ctrl

    cell, sm = setup.cell, forward.servo
    R, N = len(cell.robots), len(forward.t) - 1
    ctrl = np.zeros((N + 1, sm.model.nu))
    for k, robot in enumerate(cell.robots):
        _, ref = forward.reference(k, 1.0)
        ctrl[:, sm.axes.actuator[k]] = servo_ctrl(
            ref.tau_ff, ref.motion.q, ref.v, sm.gains[k], robot.robot.gear
        )
    q0 = np.array([forward.reference(k, 1.0)[1].motion.q[0] for k in range(R)])
    drives = [r.params.drive for r in cell.robots]

    class Env:  # the shape of a Gymnasium env around the loop: reset(), step() -> reward
        def reset(self):
            self.bank = RecordingBank(drives, forward.h, N)
            self.loop = ForwardLoop(sm.model, sm.axes, ctrl, q0, hook=self.bank)

        def step(self):
            k0 = self.loop.step_index
            k1 = self.loop.advance(997)
            return -self.loop.P_ac[k0:k1].sum(axis=0) * forward.h, self.loop.done  # −E [J]

    env = Env()
    env.reset()
    rewards, done = [], False
    while not done:
        reward, done = env.step()
        rewards.append(reward)
    bank = RecordingBank(drives, forward.h, N)
    ForwardLoop(sm.model, sm.axes, ctrl, q0, hook=bank).run()
    alone = np.array([tr.P_ac.sum() * forward.h for tr in bank.traces()])
    np.testing.assert_allclose(-np.sum(rewards, axis=0), alone, rtol=1e-12)
    assert [tr.P_ac.tolist() for tr in env.bank.traces()] == [
        tr.P_ac.tolist() for tr in bank.traces()
    ]
