"""Cell timing, Meike (43)-(51): hand cases, Table II structure, β_opt search, wear."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_close

from energy_sim.cell.timing import (
    STRATEGIES,
    CellTiming,
    RobotTiming,
    brake_durations,
    brake_timeline,
    brake_wear,
    find_beta_opt,
    strategy,
)
from energy_sim.drive.brakes import T_MIN_S, effective_brake_delay
from energy_sim.exceptions import ParameterError

# Hand cell: R1 leads (t_c = 40 s); R2 t_c = 20 s, t_h = 4 s; t_t = 6 s.
# t_gc = 40, t_ah,2 = 40 − 20 + 4 = 24, β_min,2 = 4/24 = 1/6, t_o,2 = 16.
HAND = CellTiming([RobotTiming(40.0, 2.0), RobotTiming(20.0, 4.0)], t_t_s=6.0)

# Table II: usage t_c/t_gc and β_min = t_h/t_ah; with t_gc = 45 s,
# t_h = β_min·(t_gc − t_c)/(1 − β_min) (R1: any t_h, β_min = 1). t_t = 6 s (docs/calibration.md).
TABLE2_USAGE = (1.00, 0.48, 0.79, 0.91)
TABLE2_BETA_MIN = (1.00, 0.08, 0.20, 0.38)
T_GC_S = 45.0


def _table2_cell(t_gc_s: float = T_GC_S, t_t_s: float = 6.0) -> CellTiming:
    robots = []
    for u, b in zip(TABLE2_USAGE, TABLE2_BETA_MIN, strict=True):
        t_c = u * t_gc_s
        t_h = 2.0 if b == 1.0 else b * (t_gc_s - t_c) / (1.0 - b)
        robots.append(RobotTiming(t_c, t_h))
    return CellTiming(robots, t_t_s)


# ---------------------------------------------------------------- (43)-(47)


def test_hand_cell_43_to_47():
    assert HAND.t_gc_s == 40.0  # (43)
    assert HAND.leader == 0
    assert_close(HAND.t_ah_s, (2.0, 24.0), rtol=1e-15, what="t_ah (44)")
    assert_close(HAND.beta_min, (1.0, 1 / 6), rtol=1e-15, what="β_min (45)")
    assert HAND.beta_valid(1) == (pytest.approx(1 / 6, rel=1e-15), 1.0)
    assert_close(HAND.usage, (1.0, 0.5), rtol=1e-15, what="usage")
    assert HAND.t_o_s == (38.0, 16.0)  # (46)
    assert HAND.t_s_s(1, 0.5) == 8.0  # (47)
    assert_close(HAND.t_s_s(1, [1.0, 0.25]), [4.0, 16.0], rtol=1e-15, what="t_s (47)")


def test_leader_is_not_always_the_first_robot():
    cell = CellTiming([RobotTiming(20.0, 4.0), RobotTiming(30.0, 3.0)], 0.0)
    assert cell.leader == 1 and cell.t_gc_s == 30.0
    assert cell.beta_min == (pytest.approx(4.0 / 14.0), 1.0)


def test_table2_structure_from_timing():
    cell = _table2_cell()
    assert cell.leader == 0 and cell.t_gc_s == T_GC_S
    assert_close(cell.usage, TABLE2_USAGE, rtol=1e-12, what="usage t_c/t_gc")
    assert_close(cell.beta_min, TABLE2_BETA_MIN, rtol=1e-12, what="β_min = t_h/t_ah")
    # the derived last moves are the 2-2.5 s of docs/calibration.md
    t_h = [r.t_h_s for r in cell.robots]
    assert all(2.0 <= x <= 2.5 for x in t_h), t_h
    # β_opt of R1 is forced to 100 % for every T_b: β_valid = {1}
    assert cell.beta_valid(0) == (1.0, 1.0)


def test_table2_kinks_two_local_minima_only_for_r2_at_20s():
    """Meike IV-B: only R2 with T_b = 20 s (O4) has a kink t_r = T_b inside β_valid."""
    cell = _table2_cell()
    kinks = {T_b: [cell.brake_breakpoints(k, T_b) for k in range(4)] for T_b in (20.0, 5.0, 0.1)}
    assert [len(x) for x in kinks[20.0]] == [0, 1, 0, 0]
    assert all(x == () for x in kinks[5.0] + kinks[0.1])
    (b,) = kinks[20.0][1]
    assert cell.beta_min[1] < b < 1.0
    assert_close(cell.brake_durations(1, b, 20.0).t_wait_s, 20.0, rtol=1e-12, what="t_r(kink)")


def test_table2_equal_columns_5s_and_0p1s():
    """t_γ1(5 s) − t_γ1(0.1 s) = 4.9 s over all of β_valid for R2-R4: E(β) differs by a
    constant, so β_opt at T_b = 5 s equals β_opt at 0.1 s (Table II)."""
    cell = _table2_cell()
    for k in (1, 2, 3):
        beta = np.linspace(cell.beta_min[k], 1.0, 50)
        d5, d01 = cell.brake_durations(k, beta, 5.0), cell.brake_durations(k, beta, 0.1)
        assert_close(d5.t_gamma1_s - d01.t_gamma1_s, 4.9, rtol=1e-12, what=f"R{k + 1} Δt_γ1")
        assert_close(d5.t_gamma0_s - d01.t_gamma0_s, -4.9, rtol=1e-12, what=f"R{k + 1} Δt_γ0")


# ---------------------------------------------------------------- (48)-(50)


@pytest.mark.parametrize(
    ("beta", "T_b", "expected"),
    [
        # inside β_valid: t_r = 40 + 6 − 16 − 4/β
        (0.5, 20.0, (8.0, 22.0, 20.0, 2.0, 46.0, False)),  # (49) T_b < t_r
        (0.5, 5.0, (8.0, 22.0, 5.0, 17.0, 46.0, False)),
        (0.5, 30.0, (8.0, 22.0, 22.0, 0.0, 46.0, False)),  # (49) T_b >= t_r
        (0.5, 22.0, (8.0, 22.0, 22.0, 0.0, 46.0, False)),  # T_b = t_r: no closing
        (1.0, 20.0, (4.0, 26.0, 20.0, 6.0, 46.0, False)),
        (1 / 6, 20.0, (24.0, 6.0, 6.0, 0.0, 46.0, False)),  # β_min: t_r = t_t
        # forbidden zone: home at 16 + 40 = 56 s > t_gc, then only t_t
        (0.1, 20.0, (40.0, 6.0, 6.0, 0.0, 62.0, True)),  # (50) T_b >= t_t
        (0.1, 5.0, (40.0, 6.0, 5.0, 1.0, 62.0, True)),  # (50) errata t_γ1 = T_b
        (0.1, 0.02, (40.0, 6.0, 0.1, 5.9, 62.0, True)),  # raised to t_d = 0.1 s
        (0.5, math.inf, (8.0, 22.0, 22.0, 0.0, 46.0, False)),  # never close
    ],
)
def test_brake_durations_hand(beta, T_b, expected):
    d = HAND.brake_durations(1, beta, T_b)
    assert_close(d[:5], expected[:5], rtol=1e-12, atol=1e-12, what=f"β={beta}, T_b={T_b}")
    assert d.forbidden is expected[5]
    assert isinstance(d.t_gamma1_s, float)


def test_brake_durations_vectorised_and_continuous_at_beta_min():
    beta = np.array([0.05, 0.1, 1 / 6, 0.3, 0.5, 1.0])
    d = HAND.brake_durations(1, beta, 5.0)
    for j, b in enumerate(beta):
        s = HAND.brake_durations(1, float(b), 5.0)
        assert_close([x[j] for x in d[:5]], s[:5], rtol=1e-15, what=f"β={b}")
    assert d.forbidden.tolist() == [True, True, False, False, False, False]
    # the waits and the period are continuous across the zone border
    lo, hi = (HAND.brake_durations(1, HAND.beta_min[1] * f, 5.0) for f in (1 - 1e-9, 1 + 1e-9))
    assert lo.forbidden and not hi.forbidden
    assert_close(lo[:5], hi[:5], rtol=1e-7, what="continuity at β_min")
    # waits + program = period, in both zones
    assert_close(16.0 + d.t_s_s + d.t_gamma1_s + d.t_gamma0_s, d.period_s, rtol=1e-15)


def test_leader_waits_only_the_transfer():
    d = HAND.brake_durations(0, 1.0, 5.0)
    assert (d.t_wait_s, d.t_gamma1_s, d.t_gamma0_s, d.period_s) == (6.0, 5.0, 1.0, 46.0)


def test_pure_function_matches_cell_method_and_checks_t_gc():
    r = HAND.robots[1]
    assert brake_durations(r, 0.5, 5.0, t_gc_s=40.0, t_t_s=6.0) == HAND.brake_durations(1, 0.5, 5)
    with pytest.raises(ParameterError, match=r"^t_gc_s = 19\.0"):
        brake_durations(r, 0.5, 5.0, t_gc_s=19.0, t_t_s=6.0)


def test_effective_delay():
    assert effective_brake_delay(0.0) == T_MIN_S == 0.1
    assert effective_brake_delay(0.05) == 0.1
    assert effective_brake_delay(5.0) == 5.0
    assert effective_brake_delay(0.0, T_min_s=0.0) == 0.0  # Sec. III ideal T_b = 0
    for bad in (-1.0, math.nan, "x"):
        with pytest.raises(ParameterError, match=r"^T_b_s = "):
            effective_brake_delay(bad)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: RobotTiming(0.0, 1.0), "t_c_s = 0.0"),
        (lambda: RobotTiming(-3.0, 1.0), "t_c_s = -3.0"),
        (lambda: RobotTiming(10.0, 0.0), "t_h_s = 0.0"),
        (lambda: RobotTiming(10.0, 11.0), "t_h_s = 11.0"),
        (lambda: RobotTiming(math.nan, 1.0), "t_c_s = nan"),
        (lambda: CellTiming([RobotTiming(10.0, 1.0)], -1.0), "t_t_s = -1.0"),
        (lambda: CellTiming([], 6.0), "robots = ()"),
        (lambda: CellTiming([(10.0, 1.0)], 6.0), "robots[0] = (10.0, 1.0)"),
        (lambda: HAND.brake_durations(2, 0.5, 5.0), "k = 2"),
    ],
)
def test_invalid_timing(make, field):
    with pytest.raises(ParameterError) as e:
        make()
    assert str(e.value).startswith(field + ":") or str(e.value).startswith(field + " s:")


@pytest.mark.parametrize("beta", [0.0, -0.5, 1.5, math.nan, [0.5, 0.0], "fast"])
def test_invalid_beta(beta):
    with pytest.raises(
        ParameterError, match=r"^beta = .*override ratio must be in \[0.001, 1\] \(in \(0, 1\]\)"
    ):
        HAND.brake_durations(1, beta, 5.0)
    with pytest.raises(ParameterError, match="override ratio"):
        HAND.robots[1].t_s_s(beta)


def test_transfer_time_zero_is_allowed():
    cell = CellTiming([RobotTiming(10.0, 2.0), RobotTiming(6.0, 2.0)], 0.0)
    d = cell.brake_durations(1, cell.beta_min[1], 5.0)
    assert d.t_wait_s == 0.0 and d.t_gamma0_s == 0.0 and d.period_s == 10.0


# ---------------------------------------------------------------- timeline


def test_timeline_hand():
    tl = brake_timeline(16.0, 24.0, 46.0, 20.0)
    assert tl.home_move_s == (16.0, 24.0)
    assert tl.open_s == ((0.0, 44.0),) and tl.closed_s == ((44.0, 46.0),)
    assert tl.switching_cycles == 1
    assert (tl.t_gamma1_s, tl.t_gamma0_s) == (20.0, 2.0)
    assert tl.gamma_br([0.0, 20.0, 43.99, 44.0, 46.0]).tolist() == [1, 1, 1, 0, 0]


def test_timeline_never_closes_and_minimum_delay():
    tl = brake_timeline(16.0, 24.0, 46.0, 22.0)  # T_b = wait
    assert tl.closed_s == () and tl.switching_cycles == 0 and tl.t_gamma0_s == 0
    assert tl.gamma_br([0.0, 46.0]).tolist() == [1, 1]
    tl = brake_timeline(16.0, 24.0, 46.0, 0.0)  # raised to t_d
    assert tl.closed_s == ((pytest.approx(24.1), 46.0),) and tl.switching_cycles == 1
    assert brake_timeline(16.0, 24.0, 46.0, math.inf).switching_cycles == 0


def test_timeline_equals_durations_49_50():
    cell = _table2_cell()
    for k in range(4):
        for T_b in (20.0, 5.0, 0.1):
            for beta in np.linspace(0.05, 1.0, 20):
                d = cell.brake_durations(k, float(beta), T_b)
                tl = cell.brake_timeline(k, float(beta), T_b)
                assert_close(
                    (tl.t_gamma1_s, tl.t_gamma0_s, tl.period_s),
                    (d.t_gamma1_s, d.t_gamma0_s, d.period_s),
                    rtol=1e-12,
                    atol=1e-12,
                    what=f"R{k + 1} β={beta:.3f} T_b={T_b}",
                )
                assert tl.switching_cycles == int(d.t_gamma0_s > 0)


@pytest.mark.parametrize(
    ("args", "field"),
    [
        ((-1.0, 2.0, 5.0, 1.0), "home_start_s = -1.0"),
        ((3.0, 2.0, 5.0, 1.0), "home_end_s = 2.0"),
        ((1.0, 2.0, 1.5, 1.0), "period_s = 1.5"),
        ((1.0, 2.0, 5.0, -1.0), "T_b_s = -1.0"),
    ],
)
def test_timeline_invalid(args, field):
    with pytest.raises(ParameterError, match="^" + field.replace(".", r"\.")):
        brake_timeline(*args)


def test_gamma_br_outside_period():
    with pytest.raises(ParameterError, match=r"^t_s = "):
        brake_timeline(1.0, 2.0, 5.0, 1.0).gamma_br([6.0])


# ---------------------------------------------------------------- (51)


def _two_minima(beta):
    """Local minimum at 0.3 (depth 1), global at 0.77 (depth 1.5), on a slope."""
    b = np.asarray(beta, dtype=float)
    return 0.2 * b - np.exp(-(((b - 0.3) / 0.05) ** 2)) - 1.5 * np.exp(-(((b - 0.77) / 0.04) ** 2))


def _brute(f, lo, n=200_001):
    b = np.linspace(lo, 1.0, n)
    e = f(b)
    return b[np.argmin(e)], e.min()


def test_find_beta_opt_two_minima():
    opt = find_beta_opt(lambda b: float(_two_minima(b)), 0.1)
    b_true, e_true = _brute(_two_minima, 0.1)
    assert abs(opt.beta - b_true) <= 0.005 and opt.beta > 0.6  # the global one
    assert opt.energy_J <= e_true + 1e-9
    assert opt.evaluations >= math.ceil(0.9 / 0.005) + 1
    assert find_beta_opt(_two_minima, 0.1, vectorized=True).beta == pytest.approx(opt.beta, 1e-6)


def test_find_beta_opt_monotone_at_beta_min():
    opt = find_beta_opt(lambda b: b**2, 0.38)
    assert opt.beta == 0.38 and opt.energy_J == pytest.approx(0.38**2, rel=1e-15)


def test_find_beta_opt_beta_min_one():
    assert find_beta_opt(lambda b: 7.0, 1.0) == (1.0, 7.0, 1)


def test_find_beta_opt_kink_breakpoint_is_evaluated():
    k = 0.4237  # a V-shaped minimum narrower than the grid, at a known kink
    f = lambda b: abs(b - k) * 1e3 + 0.1 * b  # noqa: E731
    opt = find_beta_opt(f, 0.1, breakpoints=[k, 1.7, -3.0])  # outside ones ignored
    assert opt.beta == k


def test_find_beta_opt_on_timing_signature_r2():
    """Toy O4 signature of Table II's R2 built from (47)-(49): two local minima split by the
    kink t_r = T_b = 20 s; the global one is found, to the resolution."""
    cell = _table2_cell()
    r2, T_b = cell.robots[1], 20.0
    P_open, P_move, c = 170.0, 160.0, 7234.0  # W, W, J/s·β⁻²: estimates for the shape only

    def energy(beta):
        d = cell.brake_durations(1, beta, T_b)
        b = np.asarray(beta, dtype=float)
        return r2.t_h_s * (P_move / b + c * b**2) + P_open * d.t_gamma1_s

    (kink,) = cell.brake_breakpoints(1, T_b)
    b = np.linspace(cell.beta_min[1], 1.0, 20_001)
    e = energy(b)
    interior_min = np.flatnonzero((e[1:-1] < e[:-2]) & (e[1:-1] < e[2:])) + 1
    assert len(interior_min) == 1  # one interior local minimum (≈ 22 %) ...
    peak = b[np.argmax(e[: interior_min[0]])]
    assert abs(peak - kink) < 1e-4  # ... behind the peak at the kink t_r = T_b
    assert e[0] < e[interior_min[0]]  # the global one at β_min, as in Table II
    opt = find_beta_opt(lambda x: float(energy(x)), cell.beta_min[1], breakpoints=[kink])
    assert abs(opt.beta - b[np.argmin(e)]) <= 0.005
    assert opt.energy_J <= e.min() + 1e-9


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"beta_min": 0.0}, "beta_min = 0.0"),
        ({"beta_min": 0.2, "resolution": 0.0}, "resolution = 0.0"),
        ({"beta_min": 0.2, "resolution": 2.0}, "resolution = 2.0"),
        ({"beta_min": 0.2, "breakpoints": [math.nan]}, "breakpoints = "),
    ],
)
def test_find_beta_opt_invalid(kwargs, field):
    with pytest.raises(ParameterError, match="^" + field.replace(".", r"\.")):
        find_beta_opt(lambda b: b, **kwargs)


def test_find_beta_opt_non_finite_energy():
    with pytest.raises(ParameterError, match=r"^energy\(0\.2\) = nan: must be a finite"):
        find_beta_opt(lambda b: math.nan if b < 0.5 else b, 0.2)


# ---------------------------------------------------------------- O1-O6, wear


def test_strategies_as_in_meike_iv_b():
    assert [s.name for s in STRATEGIES] == ["O1", "O2", "O3", "O4", "O5", "O6"]
    assert [s.T_b_s for s in STRATEGIES] == [20.0, 5.0, 0.1, 20.0, 5.0, 0.1]
    assert [s.optimise_beta for s in STRATEGIES] == [False] * 3 + [True] * 3
    assert [s.dynamic_release for s in STRATEGIES] == [False, False, True] * 2
    assert strategy("O5") is STRATEGIES[4]
    with pytest.raises(ParameterError, match=r"^strategy = 'O7': .*O1, O2, O3, O4, O5, O6"):
        strategy("O7")


def test_brake_wear_by_hand():
    # one closing per 51 s period, 6000 h/year: 6000·3600/51 = 423 529.4 cycles/year
    w = brake_wear(1, 51.0, 6000.0)
    assert_close(w.cycles_per_year, 21_600_000 / 51, rtol=1e-15, what="cycles/year")
    assert_close(w.allowed_cycles_per_year, 5e6 / 14, rtol=1e-15, what="357 142.9/year")
    assert w.exceeds_limit
    assert_close(w.years_to_limit, 5e6 * 51 / 21_600_000, rtol=1e-15, what="11.8 years")
    # two shifts, 230 days: 3680 h → 259 764.7/year, within the warranty
    assert not brake_wear(1, 51.0, 3680.0).exceeds_limit
    none = brake_wear(0, 51.0, 6000.0)
    assert (
        none.cycles_per_year == 0.0 and not none.exceeds_limit and none.years_to_limit == math.inf
    )
    assert brake_wear(2, 51.0, 3680.0).exceeds_limit  # 519 529 > 357 143


@pytest.mark.parametrize(
    ("args", "field"),
    [
        ((-1, 51.0, 6000.0), "cycles_per_period = -1"),
        ((1, 0.0, 6000.0), "period_s = 0.0"),
        ((1, 51.0, 9000.0), "production_h_per_year = 9000.0"),
    ],
)
def test_brake_wear_invalid(args, field):
    with pytest.raises(ParameterError, match="^" + field.replace(".", r"\.")):
        brake_wear(*args)


def test_find_beta_opt_refines_several_candidate_basins():
    """A narrow, deeper basin the coarse grid undersamples wins only with candidates > 1."""

    def f(b: float) -> float:  # wide basin: 0.010 at 0.30; narrow basin: 0 at 0.72
        return min(2 * (b - 0.3) ** 2 + 0.010, 40 * (b - 0.72) ** 2)

    one = find_beta_opt(f, 0.1, 0.05)  # grid nodes 0.70, 0.75 read 0.016, 0.036 > 0.010
    assert one.beta == pytest.approx(0.3, abs=1e-3) and one.energy_J == pytest.approx(0.010)
    two = find_beta_opt(f, 0.1, 0.05, candidates=2, fine_resolution=0.005)
    assert two.beta == pytest.approx(0.72, abs=1e-4) and two.energy_J < 1e-7
    with pytest.raises(ParameterError, match="candidates = 0"):
        find_beta_opt(f, 0.1, 0.05, candidates=0)
    with pytest.raises(ParameterError, match="fine_resolution"):
        find_beta_opt(lambda b: b, 1.0, candidates=1, fine_resolution=-1.0)

    def plateau(b: float) -> float:  # a flat stretch must not take every candidate slot
        return min(max(0.010, 2 * (b - 0.4) ** 2 - 0.02 + 0.010), 40 * (b - 0.72) ** 2)

    opt = find_beta_opt(plateau, 0.1, 0.05, candidates=2, fine_resolution=0.005)
    assert opt.beta == pytest.approx(0.72, abs=1e-4)
