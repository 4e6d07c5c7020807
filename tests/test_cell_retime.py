"""Re-timed standstills (energy_sim.cell.retime, CellRobot.with_standstills) equal a fresh build."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import assert_close

from energy_sim.cell.period import Cell, CellRobot
from energy_sim.cell.retime import standstill_durations, with_standstill_durations
from energy_sim.exceptions import ParameterError
from energy_sim.motion.program import ProgramSpec
from energy_sim.scenario import build_cell, load_scenario


@pytest.fixture(scope="module")
def cell(repo_root):
    return build_cell(load_scenario(repo_root / "scenarios" / "welding_cell.yaml")).cell


@pytest.fixture(scope="module")
def retimed(cell):
    """R2 (index 1) with every standstill changed, re-timed and built from scratch."""
    robot = cell.robots[1]
    d = np.array(standstill_durations(robot.program))
    new = d * np.linspace(0.6, 1.7, len(d))
    fresh = CellRobot(
        robot.name,
        robot.params,
        with_standstill_durations(robot.program, new),
        robot.dt_s,
        robot.standstill_dt_s,
    )
    return robot, robot.with_standstills(new), fresh, new


def test_retimed_samples_and_split_equal_a_fresh_build(retimed):
    _, fast, fresh, _ = retimed
    for a, b in zip(fast.plan.segments, fresh.plan.segments, strict=True):
        assert (a.t_start, a.t_end, a.name, a.kind) == (b.t_start, b.t_end, b.name, b.kind)
    m, f = fast.motion, fresh.motion
    assert np.array_equal(m.t, f.t)  # the same sample instants, bit for bit
    for name in ("segment", "APPL_RUN", "IN_HOME", "STOPPED"):
        assert np.array_equal(getattr(m, name), getattr(f, name)), name
    assert_close(m.q, f.q, rtol=0, atol=1e-12, what="q [rad]")
    assert_close(m.qd, f.qd, rtol=0, atol=1e-11, what="qd [rad/s]")
    assert_close(fast.split.tau_g, fresh.split.tau_g, rtol=0, atol=1e-8, what="tau_g [N m]")
    assert_close(fast.split.tau_I, fresh.split.tau_I, rtol=0, atol=1e-8, what="tau_I [N m]")
    assert fast.robot is retimed[0].robot  # the compiled model is shared, not rebuilt


@pytest.mark.parametrize(("beta", "T_b"), [(1.0, 20.0), (0.3, 5.0), (0.05, 0.1), (0.6, 0.1)])
def test_retimed_periods_equal_a_fresh_build(cell, retimed, beta, T_b):
    _, fast, fresh, _ = retimed
    robots_fast, robots_fresh = list(cell.robots), list(cell.robots)
    robots_fast[1], robots_fresh[1] = fast, fresh
    a = Cell(robots_fast, cell.timing.t_t_s).period(1, beta, T_b)
    b = Cell(robots_fresh, cell.timing.t_t_s).period(1, beta, T_b)
    assert a.period_s == b.period_s and a.forbidden == b.forbidden
    assert_close(a.E_J, b.E_J, rtol=1e-12, what="E [J]")
    assert_close(list(a.parts), list(b.parts), rtol=1e-12, atol=1e-9, what="parts [J]")


def test_retimed_timing_moves_only_the_standstills(retimed):
    robot, fast, _, new = retimed
    old = np.array(standstill_durations(robot.program))
    assert fast.timing.t_h_s == pytest.approx(robot.timing.t_h_s, rel=1e-15, abs=0)
    assert fast.timing.t_c_s - robot.timing.t_c_s == pytest.approx(np.sum(new - old), rel=1e-12)
    assert standstill_durations(fast.program) == tuple(new)


def test_unchanged_durations_give_the_same_numbers_bit_for_bit(cell):
    robot = cell.robots[2]
    same = robot.with_standstills(standstill_durations(robot.program))
    for beta, T_b in ((1.0, 20.0), (0.4, 0.1)):
        a = robot.energy(beta, T_b, cell.timing)
        b = same.energy(beta, T_b, cell.timing)
        assert a.E_J == b.E_J and a.parts == b.parts


def test_bad_durations_are_rejected(cell):
    robot = cell.robots[1]
    n = len(standstill_durations(robot.program))
    with pytest.raises(ParameterError, match=f"3 values given, the program has {n} standstills"):
        robot.with_standstills([1.0, 2.0, 3.0])
    bad = [1.0] * n
    bad[2] = -0.5
    with pytest.raises(
        ParameterError, match=r"durations_s\[2\] = -0.5 s: must be a finite number > 0"
    ):
        robot.with_standstills(bad)


def test_standstill_kinds_are_kept():
    program = ProgramSpec.from_dict(
        {
            "poses_deg": {"home": [0, -90, 90, 0, 0, 0], "p": [10, -90, 90, 0, 0, 0]},
            "steps": [
                {"type": "ptp", "to": "p"},
                {"type": "standstill", "duration_s": 1.0},
                {"type": "standstill", "duration_s": 2.0, "kind": "wait"},
                {"type": "home"},
            ],
        }
    )
    new = with_standstill_durations(program, [1.5, 0.5])
    assert standstill_durations(new) == (1.5, 0.5)
    assert [s.kind for s in new.steps if s.type == "standstill"] == ["process", "wait"]
