"""Brake state γ_br and switching count, Meike (35)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from energy_sim.drive.brakes import brake_schedule, moving_from_speed
from energy_sim.exceptions import DriveError, ParameterError

#            leading   move      standstill (6)       move  final standstill (6)
MOVING = [0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0]
DT = 0.1


def test_brakes_open_for_T_b_after_each_motion_end() -> None:
    s = brake_schedule(MOVING, DT, T_b_s=0.3)  # 3 samples after the end, then closed
    expected = [0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0]
    assert s.gamma_br.tolist() == expected
    assert (s.n_closings, s.n_openings) == (2, 2)


def test_long_delay_keeps_brakes_open_through_short_standstills() -> None:
    s = brake_schedule(MOVING, DT, T_b_s=0.6)  # the 6-sample standstill is bridged
    assert s.gamma_br.tolist() == [0, 0] + [1] * 17
    assert (s.n_closings, s.n_openings) == (0, 1)
    inf = brake_schedule(MOVING, DT, T_b_s=math.inf)
    assert inf.gamma_br.tolist() == [0, 0] + [1] * 17


def test_controller_minimum_and_dynamic_release_at_end() -> None:
    tiny = brake_schedule(MOVING, DT, T_b_s=0.0)  # clamped to T_min = 0.1 s: one sample
    assert tiny.gamma_br.tolist() == [0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0]
    ideal = brake_schedule(MOVING, DT, T_b_s=0.0, T_min_s=0.0)
    assert ideal.gamma_br.tolist() == MOVING
    dyn = brake_schedule(MOVING, DT, T_b_s=0.6, dynamic_release_at_end=True)
    # intermediate standstill keeps T_b; the wait after the last motion closes after T_min
    assert dyn.gamma_br.tolist() == [0, 0] + [1] * 12 + [0] * 5
    assert (dyn.n_closings, dyn.n_openings) == (1, 1)


def test_delay_rounding_at_millisecond_steps() -> None:
    moving = np.zeros(1000, dtype=bool)
    moving[:10] = True
    s = brake_schedule(moving, 1e-3, T_b_s=0.1)  # 0.1/0.001 = 100.00000000000001
    assert int(s.gamma_br.sum()) == 10 + 100


def test_moving_from_speed() -> None:
    qd = np.zeros((4, 6))
    qd[1, 3] = -0.2
    assert moving_from_speed(qd).tolist() == [False, True, False, False]


def test_bad_inputs_rejected() -> None:
    with pytest.raises(ParameterError, match=r"^T_b_s = -1.0 s: must be >= 0"):
        brake_schedule(MOVING, DT, T_b_s=-1.0, T_min_s=0.0)
    with pytest.raises(ParameterError, match=r"^dt_s = 0.0 s: must be > 0"):
        brake_schedule(MOVING, 0.0, T_b_s=1.0)
    with pytest.raises(DriveError, match="expected shape"):
        brake_schedule(np.zeros((3, 2)), DT, T_b_s=1.0)


def test_per_sample_steps_give_the_uniform_schedule():
    """The time-based rule for per-sample steps equals the uniform rule on a uniform grid."""
    import numpy as np

    from energy_sim.drive.brakes import brake_schedule

    rng = np.random.default_rng(4)
    moving = np.zeros(3000, dtype=bool)
    for start in rng.integers(0, 2800, 12):
        moving[start : start + rng.integers(5, 200)] = True
    for T_b in (0.0, 0.1, 0.25, 1.0, float("inf")):
        for dyn in (False, True):
            a = brake_schedule(moving, 1e-3, T_b, dynamic_release_at_end=dyn)
            b = brake_schedule(moving, np.full(3000, 1e-3), T_b, dynamic_release_at_end=dyn)
            assert np.array_equal(a.gamma_br, b.gamma_br), (T_b, dyn)
            assert (a.n_closings, a.n_openings) == (b.n_closings, b.n_openings)


def test_per_sample_steps_hold_for_T_b_in_time():
    import numpy as np

    from energy_sim.drive.brakes import brake_schedule

    # 1 s of motion in 10 ms steps, then 5 s of standstill in 1 ms steps
    steps = np.concatenate([np.full(100, 0.01), np.full(5000, 0.001)])
    moving = np.concatenate([np.ones(100, bool), np.zeros(5000, bool)])
    sch = brake_schedule(moving, steps, 2.0)
    start = np.concatenate(([0.0], np.cumsum(steps[:-1])))
    closed = start[sch.gamma_br == 0]
    assert closed.min() == pytest.approx(3.0, abs=1e-9)  # motion end 1 s + T_b 2 s
    assert sch.n_closings == 1
