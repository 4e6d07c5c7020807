"""Carabin Table 2 from the bundled scenario, and the optimiser itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

from energy_sim.axis.study import TestT1Config, TestTConfig, minimise_on_grid, run_axis_study
from energy_sim.exceptions import ParameterError

# Carabin & Scalera (2020) Table 2, theoretical columns, and Sec. 4.1's saving.
TABLE_2 = {
    "trapezoidal": {"T": (1.37, 137.9), "t1": (0.333, 145.9)},
    "cycloidal": {"T": (1.45, 140.1), "t1": (0.333, 152.2)},
}
TOL = 0.005  # the acceptance: within 0.5 %


@pytest.fixture(scope="module")
def study(repo_root):
    from energy_sim.axis.model import CartesianAxis

    axis = CartesianAxis(repo_root / "mjcf" / "cartesian_axis" / "scene.xml")
    return run_axis_study(
        axis, ("trapezoidal", "cycloidal"), 0.25, 1e-3, TestTConfig(), TestT1Config()
    )


@pytest.mark.parametrize("kind", ["trapezoidal", "cycloidal"])
@pytest.mark.parametrize("source", ["sim", "closed"])
def test_table_2_reproduced(study, kind, source):
    T_ref, E_T_ref = TABLE_2[kind]["T"]
    r_ref, E_r_ref = TABLE_2[kind]["t1"]
    tT = getattr(study.test_T[kind], source)
    t1 = getattr(study.test_t1[kind], source)
    # Table 2 rounds T to 0.01 s and t1/T to 0.001: compare within 0.5 % of the value
    assert tT.x == pytest.approx(T_ref, rel=TOL)
    assert tT.E_J == pytest.approx(E_T_ref, rel=TOL)
    assert t1.x == pytest.approx(r_ref, rel=TOL)
    assert t1.E_J == pytest.approx(E_r_ref, rel=TOL)
    assert not tT.at_bound and not t1.at_bound


def test_trapezoidal_saving_against_0_7_s(study):
    assert study.test_T["trapezoidal"].reduction_pct() == pytest.approx(27.5, abs=0.1)
    # the cycloidal saving follows from the same model: 32.8 %, where the paper
    # prints 33.6 % (noted in the README's errata list)
    assert study.test_T["cycloidal"].reduction_pct() == pytest.approx(32.76, abs=0.05)


def test_simulated_and_closed_form_optima_agree(study):
    for kind in ("trapezoidal", "cycloidal"):
        for res in (study.test_T[kind], study.test_t1[kind]):
            assert res.sim.x == pytest.approx(res.closed.x, rel=1e-4)
            assert res.sim.E_J == pytest.approx(res.closed.E_J, rel=1e-6)
            np.testing.assert_allclose(res.curve.sim_J, res.curve.closed_J, rtol=1e-6)


def test_minimiser_finds_the_global_of_two_local_minima():
    def f(x: float) -> float:  # local minimum near 1 (value 0.5), global near 3 (value 0)
        return min((x - 1) ** 2 + 0.5, 2 * (x - 3) ** 2)

    grid = np.linspace(0, 4, 41)
    opt = minimise_on_grid(f, grid, np.array([f(x) for x in grid]))
    assert opt.x == pytest.approx(3.0, abs=1e-4) and opt.E_J == pytest.approx(0.0, abs=1e-8)
    assert not opt.at_bound


def test_minimum_on_the_edge_is_flagged():
    grid = np.linspace(1, 2, 11)
    opt = minimise_on_grid(math.exp, grid, np.exp(grid))
    assert opt.at_bound and opt.x == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize(
    ("cls", "kwargs", "message"),
    [
        (TestTConfig, {"T_range_s": (2.0, 0.7)}, "T_range_s = [2.0, 0.7]: must satisfy 0 < low"),
        (TestTConfig, {"t1_over_T": 0.6}, "t1_over_T = 0.6: must be in [0.001, 0.5]"),
        (TestT1Config, {"T_s": -1.0}, "T_s = -1.0 s: must be in [0.001, 10000]"),
        (
            TestT1Config,
            {"t1_over_T_range": (0.2, 0.7)},
            "t1_over_T_range = [0.2, 0.7]: must be in [0.001, 0.5]",
        ),
    ],
)
def test_bad_test_configs(cls, kwargs, message):
    with pytest.raises(ParameterError) as err:
        cls(**kwargs)
    assert message in str(err.value)


def test_positive_only_accounting_costs_more(repo_root):
    """Carabin (11): a drive that cannot regenerate draws more; fast moves most."""
    from energy_sim.axis.model import CartesianAxis

    axis = CartesianAxis(repo_root / "mjcf" / "cartesian_axis" / "scene.xml")
    cfg_T, cfg_t1 = TestTConfig(T_range_s=(0.7, 2.0), points=5), TestT1Config(points=5)
    signed = run_axis_study(axis, ("cycloidal",), 0.25, 2e-3, cfg_T, cfg_t1, regenerative=True)
    drawn = run_axis_study(axis, ("cycloidal",), 0.25, 2e-3, cfg_T, cfg_t1, regenerative=False)
    s, d = signed.test_T["cycloidal"].curve, drawn.test_T["cycloidal"].curve
    np.testing.assert_allclose(s.closed_J, d.closed_J)  # the closed form is signed (4)
    assert np.all(d.sim_J >= s.sim_J - 1e-9)
    assert d.sim_J[0] - s.sim_J[0] > d.sim_J[-1] - s.sim_J[-1] >= 0


def test_ruckig_profile_is_limit_scaled(repo_root):
    from energy_sim.axis.model import AxisMotionLimits, AxisParams
    from energy_sim.axis.profiles import RuckigProfile

    lim = AxisMotionLimits.from_drive(AxisParams())
    # v from 3000 rpm through K_r; a from the torque left after Coulomb friction
    assert lim.v_max_m_s == pytest.approx(3000 / 60 * 0.25 / 6, rel=1e-12)
    assert lim.a_max_m_s2 == pytest.approx(3.91516, rel=1e-5)
    ref = RuckigProfile(0.25, lim.v_max_m_s, lim.a_max_m_s2, lim.j_max_m_s3)
    for beta in (0.9, 0.5, 0.2):
        slow = RuckigProfile(0.25, lim.v_max_m_s, lim.a_max_m_s2, lim.j_max_m_s3, beta)
        assert slow.T_s == pytest.approx(ref.T_s / beta, rel=1e-12)
        s = slow.sample(1e-3)
        assert s.q[-1] == pytest.approx(0.25, abs=1e-12) and abs(s.qd).max() <= beta * 2.0834


def test_stiff_ruckig_move_approaches_the_trapezoid(axis):
    """With a huge jerk limit the Ruckig move is Carabin's trapezoid (t1 = v/a)."""
    from energy_sim.axis.closed_form import round_trip_energy
    from energy_sim.axis.profiles import PtpProfile, RuckigProfile
    from energy_sim.axis.study import simulated_round_trip_J

    v, a = 0.3, 1.2  # reaches cruise over 0.25 m: t1 = v/a = 0.25 s
    stiff = RuckigProfile(0.25, v, a, 1e6)
    trap = PtpProfile("trapezoidal", 0.25, 0.25 / v + v / a, v / a, v / a)
    assert stiff.T_s == pytest.approx(trap.T_s, rel=1e-5)
    sim = simulated_round_trip_J(axis, stiff, 1e-4)
    assert sim == pytest.approx(round_trip_energy(trap, axis.params), rel=1e-3)


def test_ruckig_in_the_study(axis):
    cfg = TestTConfig(T_range_s=(0.4, 2.0), points=9)
    st = run_axis_study(axis, ("ruckig",), 0.25, 2e-3, cfg, TestT1Config())
    res = st.test_T["ruckig"]
    assert res.closed is None and "ruckig" not in st.test_t1
    assert st.ruckig_T_min_s == pytest.approx(0.5579, rel=1e-3)
    assert np.isnan(res.curve.sim_J[0]) and not np.isnan(res.curve.sim_J[-1])  # 0.4 s < T_O
    assert 1.3 < res.sim.x < 1.6 and res.sim.E_J == pytest.approx(141.0, rel=5e-3)
    with pytest.raises(ParameterError, match=r"the ruckig move takes at least 0\.558 s"):
        run_axis_study(
            axis,
            ("ruckig",),
            0.25,
            2e-3,
            TestTConfig(T_range_s=(0.2, 0.6), points=5),
            TestT1Config(),
        )
