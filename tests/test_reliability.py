"""Issue 15: no silent physics faults, MuJoCo warnings, Ruckig failures, readers, signals.

The strict-YAML cases are in test_scenario_yaml.py, the output-folder cases in
test_cli.py and test_output_kill.py, the mutation fuzzing in test_fuzz_scenarios.py.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import load_script

from energy_sim.cli import main, mujoco_warnings, summarise_warnings
from energy_sim.exceptions import DataError, TrajectoryError
from energy_sim.io.state_log import read_state_log


def _axis_scenario(repo_root: Path, tmp_path: Path, **edits: str) -> Path:
    text = (repo_root / "scenarios" / "cartesian_axis.yaml").read_text()
    text = text.replace("../mjcf/", f"{repo_root}/mjcf/")
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "axis.yaml"
    path.write_text(text)
    return path


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


# -- no silent physics faults ------------------------------------------------------


def test_axis_path_beyond_the_slide_range_is_refused(repo_root, tmp_path, capsys):
    """The issue's 0.4 m path on a [-0.1, 0.35] m slide: refused, naming key and range."""
    path = _axis_scenario(repo_root, tmp_path, **{"path_length_m: 0.25 ": "path_length_m: 0.4 "})
    assert main([str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert f"{path}: path_length_m: the move spans x = 0 .. 0.4 m" in line
    assert "outside the slide range [-0.1, 0.35] m" in line
    assert not (tmp_path / "out").exists()


def test_axis_model_refuses_samples_outside_its_range(axis):
    from energy_sim.axis.profiles import PtpProfile

    assert axis.range_m == (-0.10, 0.35)
    axis.check_path(np.array([0.0, 0.35]))  # the edge itself is fine
    with pytest.raises(TrajectoryError, match=r"x = 0 .. 0.36 m, outside the slide range"):
        axis.round_trip(PtpProfile("trapezoidal", 0.36, 1.0, 0.3, 0.3).sample(1e-3))


def test_axis_inverse_dynamics_has_no_constraint_forces(axis):
    import mujoco

    flags = axis.model.opt.disableflags
    assert flags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert flags & mujoco.mjtDisableBit.mjDSBL_CONTACT


def test_axis_closed_form_and_simulation_disagreeing_is_an_error(repo_root, tmp_path, capsys):
    """A damped slide is not the axis of the parameters: (7)/(8) and MuJoCo differ by 5 %."""
    model_dir = tmp_path / "mjcf"
    model_dir.mkdir()
    for name in ("scene.xml", "cartesian_axis.xml"):
        text = (repo_root / "mjcf" / "cartesian_axis" / name).read_text()
        (model_dir / name).write_text(text.replace('damping="0"', 'damping="50"'))
    path = _axis_scenario(
        repo_root,
        tmp_path,
        **{f"{repo_root}/mjcf/cartesian_axis/scene.xml": str(model_dir / "scene.xml")},
    )
    assert main([str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert line.startswith(f"energy-sim: error: {path}: trapezoidal move of 0.25 m in T = 0.7 s")
    assert "the closed form (7)/(8) 190.16 J (relative gap 4.72e-02 > 1e-06)" in line


def test_check_agreement_tolerance(axis):
    from energy_sim.axis.closed_form import round_trip_energy
    from energy_sim.axis.profiles import PtpProfile
    from energy_sim.axis.study import AGREEMENT_RTOL, check_agreement
    from energy_sim.exceptions import ConsistencyError

    prof = PtpProfile("cycloidal", 0.25, 1.0, 0.3, 0.3)
    closed = round_trip_energy(prof, axis.params)
    assert check_agreement(axis, prof, 1e-3, closed, closed * (1 + 0.9 * AGREEMENT_RTOL)) > 0
    with pytest.raises(ConsistencyError, match=r"relative gap 5.00e-0[56]"):
        # the step-halved simulation agrees; the extrapolation keeps a third of the offset
        check_agreement(axis, prof, 1e-3, closed, closed * (1 + 1.5e-4))
    with pytest.raises(ConsistencyError):
        check_agreement(axis, prof, 1e-3, closed, float("nan"))


def test_a_coarse_step_is_not_mistaken_for_a_model_fault(axis_scene):
    """dt_s = 0.05 s on a very viscous axis misses (7) by 2 % (trapezoid rule, h²);
    the Richardson extrapolation from the halved step recovers the closed form."""
    import dataclasses

    from energy_sim.axis.closed_form import round_trip_energy
    from energy_sim.axis.model import AxisParams, CartesianAxis
    from energy_sim.axis.profiles import PtpProfile
    from energy_sim.axis.study import check_agreement

    params = dataclasses.replace(
        AxisParams(),
        viscous_friction_N_s_per_m=956.5,
        winding_resistance_ohm=0.4055,
        load_mass_kg=42.76,
        incline_deg=20.0,
    )
    axis = CartesianAxis(axis_scene, params)
    prof = PtpProfile("trapezoidal", 0.25, 0.3, 0.03, 0.03)
    out, back = axis.round_trip(prof.sample(0.05))
    simulated = out.energy_J(True) + back.energy_J(True)
    closed = round_trip_energy(prof, params)
    assert simulated / closed - 1 == pytest.approx(0.0202, abs=5e-4)
    assert check_agreement(axis, prof, 0.05, closed, simulated) == pytest.approx(closed, rel=1e-12)


def test_robot_motion_outside_a_joint_range_is_refused():
    """Every sample, not only the poses, is checked against the joint ranges."""
    from energy_sim.robot.model import RobotModel
    from energy_sim.robot.params import RobotParams

    robot = RobotModel(RobotParams())
    program = {
        "poses_deg": {"home": [0, -90, 90, 0, 0, 0], "p": [30, -80, 80, 0, 20, 0]},
        "steps": [{"type": "ptp", "to": "p"}, {"type": "home"}],
    }
    from energy_sim.motion.program import ProgramSpec

    plan = robot.plan(ProgramSpec.from_dict(program))
    motion = plan.sample(0.01)
    robot.check_motion(plan, motion)  # in range
    q = motion.q.copy()
    j = len(q) // 4
    q[j, 4] = robot.ranges[4, 1] + 0.01  # A5 past its upper limit in the first move
    bad = motion._replace(q=q)
    with pytest.raises(
        TrajectoryError, match=r"move 'home -> p': A5 reaches .* deg at t = .*outside"
    ):
        robot.check_motion(plan, bad)


def test_ruckig_exceptions_become_trajectory_errors(monkeypatch):
    """``ValueError: -101 is not a valid Result`` (issue 15) names the move instead."""
    import ruckig

    from energy_sim.motion.trajectory import plan_ptp
    from energy_sim.robot.kr210 import KR210_LIMITS

    class Failing:
        def __init__(self, dofs):
            pass

        def calculate(self, inp, traj):
            raise ValueError("-101 is not a valid Result")

    monkeypatch.setattr(ruckig, "Ruckig", Failing)
    with pytest.raises(TrajectoryError, match=r"move 'home': Ruckig failed \(-101 is not"):
        plan_ptp(np.zeros(6), np.full(6, 0.1), KR210_LIMITS, name="home")


def test_tiny_move_home_override_is_refused_in_one_line(repo_root, tmp_path, capsys):
    """The override that gave Ruckig's -101: refused before planning, naming the key."""
    import yaml

    data = yaml.safe_load((repo_root / "scenarios" / "kr210_spot_welding.yaml").read_text())
    assert data["program"]["steps"][-1]["type"] == "home"
    data["program"]["steps"][-1]["override"] = 1e-6
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main([str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert str(path) in line and "override" in line and "[0.001, 1]" in line


# -- MuJoCo warnings ---------------------------------------------------------------


def test_mujoco_warnings_are_collected_and_summarised():
    import mujoco

    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint type="hinge"/><geom size="0.1" mass="1"/>'
        "</body></worldbody></mujoco>"
    )
    before = mujoco.get_mju_user_warning()
    with mujoco_warnings() as warned:
        for _ in range(3):
            d = mujoco.MjData(m)
            d.qvel[:] = 1e20
            mujoco.mj_step(m, d)
    assert mujoco.get_mju_user_warning() is before
    assert len(warned) == 3 and "QVEL" in warned[0]
    line = summarise_warnings(warned)
    assert "\n" not in line
    assert line.startswith("MuJoCo warned 3 time(s): Nan, Inf or huge value in QVEL at DOF #.")
    assert "(x3)" in line
    many = [f"kind {chr(65 + i)} at DOF {i}." for i in range(6)]
    assert summarise_warnings(many).endswith("and 3 more kinds; the numbers may be unreliable")


# -- readers and scripts -----------------------------------------------------------

HEADER = "time_s,APPL_RUN,IN_HOME,STOPPED\n"


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", r"the file is empty"),
        (b"t,a,b,c\n0,1,0,0\n", r"line 1: header must be time_s,APPL_RUN,IN_HOME,STOPPED"),
        (HEADER.encode() + b"0,1,0,0\n0.1,1,0", r"line 3: expected 4 values"),  # truncated
        (HEADER.encode() + b"0,1,0,0\nnan,1,0,0\n", r"line 3, column time_s: 'nan' must be finite"),
        (HEADER.encode() + b"0,1,0,0\n1e400,1,0,0\n", r"line 3, column time_s: .* finite"),
        (HEADER.encode() + b"0,1,0,0\nx,1,0,0\n", r"line 3, column time_s: 'x' is not a number"),
        (
            HEADER.encode() + b"0,1,0,0\n0.2,1,0,0\n0.1,1,0,0\n",
            r"line 4, column time_s: 0.1 s does not increase \(previous 0.2 s\)",
        ),
        (HEADER.encode() + b"0,1,0,0\n0.1,1,2,0\n", r"line 3, column IN_HOME: '2': must be 0 or 1"),
        (HEADER.encode() + b"0,1,0,0\n", r"needs at least 2 samples, got 1"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", r"not UTF-8 text .*binary"),
        (HEADER.encode() + b"0,1,0,0\n0.1,1,\x00,0\n", r"line 3"),
    ],
)
def test_state_log_reader_names_file_line_and_column(tmp_path, content, message):
    path = tmp_path / "log.csv"
    path.write_bytes(content)
    with pytest.raises(DataError, match=message) as info:
        read_state_log(path)
    assert str(info.value).startswith(f"{path}: ")


def test_state_log_reader_missing_and_folder(tmp_path):
    with pytest.raises(DataError, match="state log not found"):
        read_state_log(tmp_path / "nope.csv")
    with pytest.raises(DataError, match="is not a file"):
        read_state_log(tmp_path)


@pytest.mark.parametrize("script", ["state_log_timings", "calibrate_cell"])
def test_scripts_refuse_binary_and_missing_files_in_one_line(repo_root, tmp_path, script):
    binary = tmp_path / "bin.dat"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00" * 10)
    for arg in (binary, tmp_path / "missing.yaml", tmp_path):
        proc = subprocess.run(
            [sys.executable, str(repo_root / "scripts" / f"{script}.py"), str(arg)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert proc.returncode == 2, (arg, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and str(arg) in lines[0] and "Traceback" not in proc.stderr


def test_calibrate_cell_refuses_other_kinds(repo_root, capsys):
    mod = load_script(repo_root, "calibrate_cell")
    assert mod.main([str(repo_root / "scenarios" / "cartesian_axis.yaml")]) == 2
    assert "kind must be welding_cell" in capsys.readouterr().err


# -- signals and pipes -------------------------------------------------------------


def _cli(args: list[str], **kw) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(
        [sys.executable, "-m", "energy_sim.run", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        **kw,
    )


@pytest.mark.parametrize("delay_s", [0.05, 0.3, 0.8])
def test_ctrl_c_is_one_line_exit_130_and_no_output(repo_root, tmp_path, delay_s):
    """Interrupted at several instants (lazy imports included: CPython 3.11 would end
    such a process by SIGINT, status -2, without the console entry's exit)."""
    out = tmp_path / "out"
    proc = _cli([str(repo_root / "scenarios" / "cartesian_axis.yaml"), "--out", str(out)])
    # wait until the study runs (its first progress line), then interrupt
    line = proc.stderr.readline()
    assert "solving" in line, line
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    rest = [x for x in stderr.splitlines() if "solving" not in x]
    if proc.returncode == 0:  # the run was faster than the delay: complete output
        assert (out / "results.json").is_file()
        return
    assert proc.returncode == 130, stderr
    if rest == [f"energy-sim: interrupted; the outputs are complete in {out}/"]:
        assert (out / "results.json").is_file()  # interrupted while printing the report
        return
    assert rest == ["energy-sim: interrupted; no output written (an earlier result is unchanged)"]
    assert stdout == "" and not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".energy_sim")]


def test_output_piped_into_head_is_quiet(repo_root, tmp_path):
    out = tmp_path / "out"
    cmd = (
        f"{sys.executable} -m energy_sim.run {repo_root / 'scenarios' / 'cartesian_axis.yaml'} "
        f"--out {out} --quiet | head -n 1"
    )
    proc = subprocess.run(
        ["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True, timeout=300
    )
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert len(proc.stdout.splitlines()) == 1
    assert (out / "results.json").is_file()  # the outputs are complete
