"""Carabin (5)/(6) profiles: boundary conditions, consistency, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import assert_close

from energy_sim.axis.profiles import PtpProfile
from energy_sim.exceptions import TrajectoryError

CASES = [(1.0, 0.25, 0.25), (1.37, 1.37 / 3, 1.37 / 3), (0.8, 0.1, 0.5), (1.0, 0.5, 0.5)]


@pytest.mark.parametrize("kind", ["trapezoidal", "cycloidal"])
@pytest.mark.parametrize(("T", "t1", "t3"), CASES)
def test_rest_to_rest_over_L(kind, T, t1, t3):
    p = PtpProfile(kind, 0.25, T, t1, t3)
    s = p.sample(1e-4)
    assert s.t[0] == 0.0 and s.t[-1] == T
    assert_close([s.q[0], s.q[-1]], [0.0, 0.25], rtol=0, atol=1e-12, what="q(0), q(T)")
    assert_close([s.qd[0], s.qd[-1]], [0.0, 0.0], rtol=0, atol=1e-12, what="qd(0), qd(T)")
    assert_close(s.qd.max(), p.v0, rtol=1e-12, what="cruise speed v0")
    # velocity integrates to the path, acceleration to zero net velocity change
    assert_close(np.trapezoid(s.qd, s.t), 0.25, rtol=1e-6, what="integral of qd")
    # (trapezoid rule on the sine ramps: O(dt²) error, ~4e-7 m/s for t1 = 0.1 s)
    assert_close(np.trapezoid(s.qdd, s.t), 0.0, rtol=0, atol=2e-6 * p.v0, what="integral of qdd")
    # q is the integral of qd everywhere (cumulative trapezoid)
    cum = np.concatenate([[0], np.cumsum(np.diff(s.t) * 0.5 * (s.qd[1:] + s.qd[:-1]))])
    assert_close(cum, s.q, rtol=0, atol=1e-7, what="q vs cumulative integral of qd")
    assert np.all(np.diff(s.t) >= 0) and np.all(np.diff(s.t) <= 1e-4 + 1e-15)


def test_phase_boundaries_are_nodes_with_one_sided_values():
    p = PtpProfile("trapezoidal", 0.25, 1.0, 0.3, 0.2)
    s = p.sample(1e-3)
    for tb, before, after in ((0.3, p.v0 / 0.3, 0.0), (0.8, 0.0, -p.v0 / 0.2)):
        k = np.flatnonzero(np.isclose(s.t, tb, atol=1e-12))
        assert len(k) == 2, "a boundary node appears twice"
        assert_close(s.qdd[k], [before, after], rtol=1e-12, what="one-sided accelerations")


def test_cycloidal_acceleration_is_continuous():
    s = PtpProfile("cycloidal", 0.25, 1.0, 0.3, 0.3).sample(1e-3)
    assert np.max(np.abs(np.diff(s.qdd))) < 0.05 * np.max(np.abs(s.qdd))


def test_evaluate_matches_sample_and_clamps():
    p = PtpProfile("cycloidal", 0.25, 1.0, 0.3, 0.4)
    q, qd, _ = p.evaluate(np.array([-1.0, 0.5, 2.0]))
    assert (
        q[0] == 0.0 and q[2] == pytest.approx(0.25) and qd[0] == 0.0 and qd[2] == pytest.approx(0)
    )
    assert q[1] == pytest.approx(p.v0 * (0.5 - 0.15))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("trapezoidal", 0.25, 1.0, 0.6, 0.5), "t1_s + t3_s = 1.1 s exceeds T_s = 1.0 s"),
        (("trapezoidal", 0.25, 0.0, 0.1, 0.1), "T_s = 0.0 s: must be in [1e-6, 10000]"),
        (("cycloidal", -0.25, 1.0, 0.1, 0.1), "L_m = -0.25 m: must be in [1e-9, 100]"),
        (("cycloidal", 0.25, 1.0, 0.0, 0.1), "t1_s = 0.0 s: must be in [1e-6, 10000]"),
        (("cycloidal", 0.25, 1.0, 0.1, float("nan")), "t3_s = nan s: must be in [1e-6, 10000]"),
        (("scurve", 0.25, 1.0, 0.1, 0.1), "kind = 'scurve': unknown profile; allowed: "),
    ],
)
def test_invalid_profiles_are_rejected(args, message):
    with pytest.raises(TrajectoryError) as err:
        PtpProfile(*args)
    assert message in str(err.value)


@pytest.mark.parametrize("dt", [0.0, -1e-3, 2.0, float("inf")])
def test_invalid_step(dt):
    with pytest.raises(TrajectoryError, match=r"dt_s = .*must be >= 1e-6 s and <= T_s"):
        PtpProfile("trapezoidal", 0.25, 1.0, 0.3, 0.3).sample(dt)
