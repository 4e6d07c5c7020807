"""The batched environments: make_vec's vector entry points, bit for bit the single envs;
the period tables behind the welding cell's batch (their error, their exact timing)."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from conftest import assert_close

from energy_sim.cell.table import (
    COLUMNS,
    N_PARTS,
    CellTables,
    DrawnTable,
    DrawnTables,
    PeriodTable,
    _jumps,
    period_table,
)
from energy_sim.cell.variability import TYPICAL, ProductionVariability
from energy_sim.envs import CARTESIAN_AXIS_ID, WELDING_CELL_ID
from energy_sim.envs.vector import (
    CartesianAxisVectorEnv,
    WeldingCellVectorEnv,
    make_vector_env,
)
from energy_sim.envs.welding_cell import WeldingCellEnv, cell_setup
from energy_sim.exceptions import ParameterError

VEC = "vector_entry_point"


def make_vec(env_id: str, n: int, **kwargs):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode=VEC, **kwargs)


def sync_vec(env_id: str, n: int, **kwargs):
    """The reference: N single envs (gym.make: TimeLimit and checkers) in SyncVectorEnv."""
    return gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, **kwargs)] * n, autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP
    )


def assert_identical(a, b, path: str = "") -> None:
    """Equal to the last bit, with the same keys, dtypes and shapes (info masks too)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (path, set(a) ^ set(b))
        for key in a:
            assert_identical(a[key], b[key], f"{path}/{key}")
        return
    if isinstance(a, tuple):  # (obs, info) of a reset
        assert isinstance(b, tuple) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_identical(x, y, f"{path}[{i}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert (a.dtype, a.shape) == (b.dtype, b.shape), (path, a.dtype, b.dtype, a.shape, b.shape)
    assert a.tobytes() == b.tobytes(), f"{path}: {a} != {b}"


def run_both(env_id: str, n: int, steps: int, seed: int, **kwargs) -> int:
    """Step the batched env and the SyncVectorEnv reference with the same actions (some
    out of range or NaN); assert every output identical; return the episodes ended."""
    batched, reference = make_vec(env_id, n, **kwargs), sync_vec(env_id, n, **kwargs)
    try:
        assert_identical(batched.reset(seed=seed), reference.reset(seed=seed), "reset")
        rng = np.random.default_rng(seed)
        ended = 0
        for t in range(steps):
            action = rng.uniform(-1.2, 1.2, batched.action_space.shape).astype(np.float32)
            action[rng.random(action.shape) < 0.02] = np.nan
            out, ref = batched.step(action), reference.step(action)
            for name, x, y in zip(
                ("obs", "reward", "term", "trunc", "info"), out, ref, strict=True
            ):
                assert_identical(x, y, f"step {t} {name}")
            ended += int(np.count_nonzero(out[2] | out[3]))
        return ended
    finally:
        batched.close()
        reference.close()


# --- the batched welding cell ---------------------------------------------------------


def test_make_vec_gives_the_native_batched_envs():
    cell = make_vec(WELDING_CELL_ID, 3, evaluation="table")
    axis = make_vec(CARTESIAN_AXIS_ID, 3)
    try:
        assert isinstance(cell.unwrapped, WeldingCellVectorEnv)
        assert isinstance(axis.unwrapped, CartesianAxisVectorEnv)
        for env, obs_shape in ((cell, (3, 4, 7)), (axis, (3, 3))):
            assert env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
            assert env.num_envs == 3 and env.observation_space.shape == obs_shape
            assert env.unwrapped.max_episode_steps == env.spec.max_episode_steps
        # an exact (default) evaluation: Gymnasium's SyncVectorEnv over single envs
        exact = make_vec(WELDING_CELL_ID, 2)
        assert isinstance(exact, gym.vector.SyncVectorEnv)
        exact.close()
    finally:
        cell.close()
        axis.close()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"max_episode_steps": 37},
        # late cycles end episodes at different steps (terminations, staggered resets)
        {"allow_late": True, "terminate_on_violation": True, "max_episode_steps": 50},
        {"brake_delay": 20.0, "max_episode_steps": 9},
        {"brake_delay": float("inf"), "beta_range": (0.1, 0.9), "max_episode_steps": 11},
    ],
    ids=["default", "late-terminating", "T_b-20s", "brakes-open"],
)
def test_batched_cell_equals_single_table_envs_bit_for_bit(kwargs):
    steps = 1000 if kwargs.get("allow_late") else 120
    ended = run_both(WELDING_CELL_ID, 4, steps, seed=5, evaluation="table", **kwargs)
    assert ended > 4  # autoresets happened


@pytest.mark.parametrize(
    ("n", "steps", "kwargs"),
    [
        # typical variability drawn per episode: 1000 steps, resets every 100
        (3, 1000, {"variability": True, "max_episode_steps": 100}),
        # a draw before every cycle, one factor per robot, late cycles paid and ending
        # episodes at random steps (staggered resets)
        (
            2,
            30,
            {
                "variability": {
                    "standstill_scale": (0.8, 1.2),
                    "per": "robot",
                    "transfer_time_s": (4.0, 8.0),
                    "resample": "cycle",
                },
                "allow_late": True,
                "terminate_on_violation": True,
                "max_episode_steps": 7,
            },
        ),
    ],
    ids=["per-episode", "per-cycle-late"],
)
def test_batched_cell_equals_single_table_envs_bit_for_bit_with_variability(n, steps, kwargs):
    """Each env draws its cell timing from its own seeded generator (s + i), at its resets
    and (resample="cycle") after each cycle: the draws, the corrected tables and every
    output as N single envs' in a SyncVectorEnv."""
    ended = run_both(WELDING_CELL_ID, n, steps, seed=9, evaluation="table", **kwargs)
    assert ended >= n  # autoresets happened, each with a new draw


def test_batched_envs_draw_different_timings():
    env = make_vec(WELDING_CELL_ID, 3, evaluation="table", variability=True)
    try:
        obs, info = env.reset(seed=[1, 2, 1])
        assert info["t_gc_s"][0] == info["t_gc_s"][2] != info["t_gc_s"][1]
        assert np.array_equal(obs[0], obs[2]) and not np.array_equal(obs[0], obs[1])
        # each env's own β_min (observation column 4) is its action's low end: on time
        _, _, _, _, info = env.step(-np.ones(env.action_space.shape))
        assert not info["late"].any()
        assert_close(info["beta"], np.clip(obs[:, :, 4], 0.02, 1.0), rtol=1e-6, what="β_min")
        assert info["beta"][0, 1] == info["beta"][2, 1] != info["beta"][1, 1]
    finally:
        env.close()


def test_batched_axis_equals_single_envs_bit_for_bit_with_variability():
    # random path lengths per round trip (each env its own seeded generator), a bound
    # that ends episodes at random steps, 1000 steps
    ended = run_both(
        CARTESIAN_AXIS_ID,
        6,
        1000,
        seed=11,
        profile="cycloidal",
        path_length_range_m=(0.2, 0.8),
        max_round_trip_s=2.6,
        terminate_on_violation=True,
        late_penalty_J_per_s=40.0,
        max_episode_steps=40,
    )
    assert ended > 100


def test_exact_vector_env_is_the_single_envs():
    n = 2
    venv = make_vector_env(n, max_episode_steps=5)
    single = WeldingCellEnv()
    try:
        venv.reset(seed=0)
        single.reset(seed=0)
        action = np.array([[0.3, -0.2, 0.5, 0.1]] * n, dtype=np.float32)
        _, reward, _, _, info = venv.step(action)
        _, expected, _, _, _ = single.step(action[0])
        assert reward.tolist() == [expected] * n and info["energy_kJ"].shape == (n, 4)
    finally:
        venv.close()


def test_the_vector_conventions():
    """Gymnasium's conventions for a vector env: spaces hold what it returns, returned
    arrays are fresh, reset seeds reproduce, reset_mask resets only the masked envs, the
    standard vector wrappers run on it."""
    env = make_vec(WELDING_CELL_ID, 4, evaluation="table", max_episode_steps=3)
    try:
        obs, info = env.reset(seed=1)
        assert obs in env.observation_space and set(info) == {
            "t_gc_s", "_t_gc_s", "t_t_s", "_t_t_s", "nominal_cycle_time_s",
            "_nominal_cycle_time_s",
        }  # fmt: skip
        env.action_space.seed(0)
        action = env.action_space.sample()
        obs2, reward, term, trunc, info = env.step(action)
        assert obs2 in env.observation_space and reward.dtype == np.float64
        assert term.dtype == trunc.dtype == np.bool_ and info["_energy_kJ"].all()
        obs3 = env.step(action)[0]
        assert np.array_equal(obs2, obs3) and obs2 is not obs3  # a repeated action
        obs3[:] = 0.0
        assert env.step(action)[0].any()  # the env kept no reference to what it returned
        # the third step truncated every env: the next step resets them all
        _, reward, term, trunc, info = env.step(action)
        assert not reward.any() and not (term | trunc).any() and "energy_kJ" not in info
        energy = env.step(action)[4]["energy_kJ"]
        mask = np.array([True, False, True, False])
        obs, info = env.reset(options={"reset_mask": mask})
        assert not obs[mask, :, -1].any()  # reset: no last energy
        assert np.array_equal(obs[~mask, :, -1], energy[~mask].astype(np.float32))  # kept
        assert info["_t_gc_s"].tolist() == mask.tolist()
    finally:
        env.close()
    wrapped = gym.wrappers.vector.RecordEpisodeStatistics(
        make_vec(WELDING_CELL_ID, 2, evaluation="table", max_episode_steps=4)
    )
    wrapped = gym.wrappers.vector.DictInfoToList(wrapped)
    try:
        wrapped.reset(seed=0)
        total = np.zeros(2)
        for _ in range(4):
            _, reward, _, trunc, infos = wrapped.step(np.zeros((2, 4), dtype=np.float32))
            total += reward
        assert trunc.all() and len(infos) == 2
        assert_close([i["episode"]["r"] for i in infos], total, rtol=1e-12, what="returns")
    finally:
        wrapped.close()


def test_invalid_batched_actions_and_arguments_are_named():
    strict = make_vec(WELDING_CELL_ID, 3, evaluation="table", invalid_action="raise")
    try:
        strict.reset(seed=0)
        action = np.zeros((3, 4), dtype=np.float32)
        action[2, 1] = np.nan
        with pytest.raises(ParameterError, match=r"actions\[2, 1\] \(beta\[R2\]\) = nan"):
            strict.step(action)
        with pytest.raises(ParameterError, match=r"actions: shape \(4,\), expected \(3, 4\)"):
            strict.step(np.zeros(4))
    finally:
        strict.close()
    with pytest.raises(ParameterError, match="num_envs = 0: must be an integer >= 1"):
        make_vector_env(0)
    env = WeldingCellVectorEnv(2)
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        env.step(np.zeros((2, 4)))  # as a single env: no step before a reset
    with pytest.raises(ParameterError, match=r"must be a numpy bool array of shape \(2,\)"):
        env.reset(options={"reset_mask": np.array([1, 0])})
    with pytest.raises(ParameterError, match="got a list"):
        env.reset(options={"reset_mask": [True, False]})
    with pytest.raises(ParameterError, match="options = \\[1\\]: must be a dict or None"):
        env.reset(options=[1])
    with pytest.raises(ParameterError, match=r"seed\[1\] = 2.5: must be an integer or None"):
        env.reset(seed=[1, 2.5])
    with pytest.raises(ParameterError, match=r"seed = 1\.5: must be None, an integer or a list"):
        env.reset(seed=1.5)
    env.reset(seed=0, options={"reset_mask": np.array([True, False])})
    with pytest.raises(gym.error.ResetNeeded, match=r"envs \[1\] never reset"):
        env.step(np.zeros((2, 4)))  # a partial first reset leaves env 1 unstarted
    with pytest.raises(ParameterError, match=r"max_episode_steps = 0: must be an integer >= 1, -1"):
        WeldingCellVectorEnv(2, max_episode_steps=0)


def test_episode_limits_read_as_gymnasium_make_reads_them():
    """None: the registration's limit; -1: none (as gym.make's TimeLimit)."""
    assert WeldingCellVectorEnv(1).max_episode_steps == 600
    assert WeldingCellVectorEnv(1, max_episode_steps=-1).max_episode_steps is None
    axis = make_vec(CARTESIAN_AXIS_ID, 1, max_episode_steps=None)
    reference = sync_vec(CARTESIAN_AXIS_ID, 1, max_episode_steps=None)
    axis.reset(seed=0)
    reference.reset(seed=0)
    for _ in range(100):
        out, ref = axis.step(np.zeros((1, 2))), reference.step(np.zeros((1, 2)))
    assert out[3].tolist() == ref[3].tolist() == [True]  # both truncated at 100
    unlimited = make_vec(CARTESIAN_AXIS_ID, 1, max_episode_steps=-1)
    unlimited.reset(seed=0)
    assert not any(unlimited.step(np.zeros((1, 2)))[3][0] for _ in range(150))


def test_a_path_length_outside_the_profile_limits_is_refused_as_by_the_single_env():
    from energy_sim.exceptions import TrajectoryError

    kwargs = {"path_length_range_m": (1e-12, 1.01e-9)}  # draws below the 1e-9 m floor
    single = gym.make(CARTESIAN_AXIS_ID, **kwargs)
    single.reset(seed=0)
    with pytest.raises(TrajectoryError) as expected:
        single.step(np.zeros(2))
    batch = make_vec(CARTESIAN_AXIS_ID, 2, **kwargs)
    batch.reset(seed=0)
    with pytest.raises(TrajectoryError, match="L_m = ") as got:
        batch.step(np.zeros((2, 2)))
    assert str(got.value).split("=")[0] == str(expected.value).split("=")[0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dynamics": "forward"}, "with dynamics = 'forward'"),
        ({"action": "per_move"}, "with action = 'per_move'"),
        ({"brake_delay": "action"}, "with brake_delay = 'action'"),
        ({"evaluation": "spline"}, "evaluation = 'spline': must be 'exact' or 'table'"),
    ],
)
def test_a_table_refuses_what_it_cannot_hold(kwargs, message):
    kwargs = {"evaluation": "table", **kwargs}
    with pytest.raises(ParameterError, match=message):
        WeldingCellEnv(**kwargs)
    if kwargs["evaluation"] == "table":  # the batched env, through make_vec, alike
        with pytest.raises(ParameterError, match=message):
            make_vec(WELDING_CELL_ID, 2, **kwargs)


# --- the tables -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def cell():
    return cell_setup(None).cell


@pytest.mark.parametrize(("T_b", "late"), [(5.0, False), (5.0, True), (20.0, False)])
def test_a_table_is_the_exact_period_to_its_stated_error(cell, T_b, late):
    """Energies within 1e-7 relative of the exact evaluation (measured ≤ 4.1e-8) and of the
    table's own estimate; the timing (period, forbidden zone, brake cycles) bit for bit."""
    tm = cell.timing
    rng = np.random.default_rng(2)
    for k, robot in enumerate(cell.robots):
        lo = 0.02 if late else max(tm.beta_min[k], 0.02)
        table = PeriodTable(cell, k, T_b, lo, 1.0)
        beta = np.concatenate([rng.uniform(lo, 1.0, 60), [lo, 1.0], table.beta[:3]])
        if late and tm.beta_min[k] < 1.0:  # both sides of the forbidden zone's edge, β_min
            beta = np.concatenate([beta, tm.beta_min[k] * (1 + np.array([-1e-7, 1e-7]))])
        values = table.lookup(beta)
        timing = table.timing(beta)
        worst = 0.0
        for i, b in enumerate(beta.tolist()):
            p = robot.energy(b, T_b, tm)
            worst = max(worst, abs(values[i, :N_PARTS].sum() - p.E_J) / p.E_J)
            assert (timing.period_s[i], timing.forbidden[i], timing.brake_cycles[i]) == (
                p.period_s,
                p.forbidden,
                p.brake_cycles,
            )
        assert worst <= 1e-7 and worst <= 2.0 * table.error_rel + 1e-12, (k, worst)
        # at a knot the table is the exact period, every column
        j = min(1, len(table.beta) - 1)  # (the leading robot's range is one β: β_min = 1)
        knot = robot.energy(float(table.beta[j]), T_b, tm)
        row = table.lookup(table.beta[j : j + 1])[0]
        assert_close(row[:N_PARTS], list(knot.parts), rtol=1e-15, what="knot parts")
        # the interpolated ledger closes (each column is linear in closed knots)
        led = dict(zip(COLUMNS, values.T, strict=True))
        rest = sum(led[c] for c in COLUMNS[N_PARTS:] if c not in ("E_ac_J",))
        assert_close(led["E_ac_J"], rest, rtol=1e-9, what="interpolated ledger")


WIDE = ProductionVariability(
    standstill_scale=(0.5, 2.0), per="robot", transfer_time_s=(0.5, 3.0)
)  # short waits at home: the DC bus often still charged at the period's start


@pytest.mark.parametrize(
    ("T_b", "variability"),
    [(1.0, TYPICAL), (5.0, TYPICAL), (1.0, WIDE)],
    ids=["typical-1s", "typical-5s", "wide-1s"],
)
def test_a_drawn_table_is_the_exact_period_at_its_timing(cell, T_b, variability):
    """The scenario's table corrected to a drawn timing: energies within 5e-7 relative of
    the exact period at that timing (measured ≤ 2.8e-7 typical, 3.8e-7 wide) and within
    4× its estimate; the timing bit for bit; at a correction knot every column exact;
    the ledger closing."""
    rng = np.random.default_rng(12)
    base = tuple(period_table(cell, k, T_b, 0.02, 1.0) for k in range(len(cell.robots)))
    for _ in range(2):
        drawn = variability.draw_cell(cell, rng)
        tm = drawn.timing
        lo = np.minimum(np.maximum(np.asarray(tm.beta_min, dtype=float), 0.02), 1.0)
        tables = [DrawnTable(base[k], drawn, k, float(lo[k]), 1.0) for k in range(len(lo))]
        batch = DrawnTables(base, 1)
        batch.set(0, tables)
        for k, robot in enumerate(drawn.robots):
            t = tables[k]
            beta = np.unique(
                np.concatenate([rng.uniform(lo[k], 1.0, 40), t.beta, t.beta * (1 + 3e-7)])
            )
            beta = beta[(beta >= lo[k]) & (beta <= 1.0)]
            worst = 0.0
            for b in beta.tolist():
                x = np.ones((1, len(lo)))
                x[0, k] = b
                c = batch.evaluate(x)
                p = robot.energy(b, T_b, tm)
                worst = max(worst, abs(c.values[0, k, :N_PARTS].sum() - p.E_J) / p.E_J)
                assert (c.period_s[0, k], c.forbidden[0, k], c.brake_cycles[0, k]) == (
                    p.period_s,
                    p.forbidden,
                    p.brake_cycles,
                )
                if b in t.beta:  # a knot: every column the exact period's
                    exact = [*p.parts, *(getattr(p.ledger, f) for f in COLUMNS[N_PARTS:])]
                    assert_close(c.values[0, k], exact, rtol=1e-12, atol=1e-9, what="knot")
                led = dict(zip(COLUMNS, c.values[0, k], strict=True))
                rest = sum(led[f] for f in COLUMNS[N_PARTS:] if f != "E_ac_J")
                assert_close(led["E_ac_J"], rest, rtol=1e-9, what="ledger")
            assert worst <= 5e-7 and worst <= 4.0 * t.error_rel, (k, worst, t.error_rel)


def test_a_drawn_bus_edge_is_a_pair_of_knots(cell):
    """Short transfer times leave the DC bus charged at the period's start above some β:
    the phases bend there (energy moves between the program and the hold); the drawn
    table locates the edge to BUS_ATOL, a knot on each side, and the split of the
    period stays within 2e-5 of its energy beside it."""
    from energy_sim.cell.table import BUS_ATOL, _bus_idle

    v = ProductionVariability(transfer_time_s=(0.5, 0.5))
    drawn = v.draw_cell(cell, np.random.default_rng(0))
    tm, k = drawn.timing, 3
    base = period_table(cell, k, 5.0, 0.02, 1.0)
    t = DrawnTable(base, drawn, k, float(tm.beta_min[k]), 1.0)
    robot = drawn.robots[k]
    idle = [_bus_idle(robot.energy(b, 5.0, tm)) for b in t.beta.tolist()]
    edges = [j for j in range(len(idle) - 1) if idle[j] != idle[j + 1]]
    assert len(edges) == 1, idle
    a, b = t.beta[edges[0]], t.beta[edges[0] + 1]
    assert b - a <= BUS_ATOL
    batch = DrawnTables((base,), 1)
    batch.set(0, [t])
    for x in (a - 1e-3, b + 1e-3, b + 5e-3):
        p = robot.energy(x, 5.0, tm)
        row = batch.evaluate(np.array([[x]])).values[0, 0, :N_PARTS]
        assert np.max(np.abs(row - np.array(p.parts))) <= 2e-5 * p.E_J


def test_batched_draws_keep_only_their_corrections():
    """An env's draw keeps its corrections and timing (~13 kB), not the drawn cell it was
    built from (its robots' samples and caches: ~36 MB each, freed after the draw)."""
    import gc
    import tracemalloc

    def retained(n: int) -> int:
        gc.collect()
        tracemalloc.start()
        env = make_vec(WELDING_CELL_ID, n, evaluation="table", variability=True)
        env.reset(seed=0)
        gc.collect()
        size = tracemalloc.get_traced_memory()[0]
        tracemalloc.stop()
        env.close()
        return size

    retained(1)  # the shared tables and compiled kernels built first
    per_env = (retained(5) - retained(1)) / 4
    assert per_env < 500e3, per_env


def test_a_drawn_table_outside_its_base_is_refused(cell):
    base = period_table(cell, 1, 5.0, 0.1, 1.0)
    with pytest.raises(ParameterError, match=r"beta range \[0.05, 1.0\]: must lie in"):
        DrawnTable(base, cell, 1, 0.05, 1.0)


def test_table_env_with_variability_is_the_exact_env_to_the_table_error():
    """The same seed draws the same timings in both evaluations (resample="cycle": a new
    one every step); rewards agree to the drawn tables' error, the timing exactly."""
    variability = {**dataclasses.asdict(TYPICAL), "resample": "cycle"}
    exact = WeldingCellEnv(variability=variability, allow_late=True)
    table = WeldingCellEnv(variability=variability, allow_late=True, evaluation="table")
    o_exact, _ = exact.reset(seed=3)
    o_table, _ = table.reset(seed=3)
    assert_identical(o_table, o_exact, "reset obs")
    assert isinstance(table._tables, DrawnTables) and 0 < table.table_error_rel < 3e-7
    rng = np.random.default_rng(5)
    for step in range(8):
        a = rng.uniform(-1, 1, 4)
        o_exact, r_exact, _, _, i_exact = exact.step(a)
        o_table, r_table, _, _, i_table = table.step(a)
        assert_close(r_table, r_exact, rtol=5e-7, what=f"reward {step}")
        assert_identical(o_table[:, :-1], o_exact[:, :-1], f"timing obs {step}")
        assert i_table.keys() == i_exact.keys()
        for key in ("beta", "period_s", "late", "brake_cycles", "feasible", "t_t_s", "t_gc_s"):
            assert_identical(i_table[key], i_exact[key], key)


def test_jumps_are_found_and_kinks_are_not():
    x = np.linspace(0.0, 1.0, 201)
    smooth = 100.0 + np.sin(3 * x)
    assert len(_jumps(smooth)) == 0
    kink = 100.0 + np.abs(x - 0.4013) * 50
    assert len(_jumps(kink)) == 0
    jump = smooth + np.where(x > 0.6012, 2.0, 0.0)
    assert _jumps(jump).tolist() == [120]


def test_a_jump_is_located_and_both_its_sides_are_knots(cell):
    """A period whose energy steps by 200 J at β* (as a chopper episode less would): the
    table locates β* to JUMP_ATOL and is exact on both sides of it."""
    import dataclasses

    from energy_sim.cell.table import JUMP_ATOL

    edge = 0.5531234567

    class Stepped(PeriodTable):
        def _energy(self, beta):
            p = super()._energy(beta)
            if beta <= edge:
                return p
            parts = p.parts._replace(program_J=p.parts.program_J + 200.0)
            return dataclasses.replace(p, parts=parts)

    k = 2
    table = Stepped(cell, k, 5.0, cell.timing.beta_min[k], 1.0, points=513)
    assert len(table.edges) == 1 and abs(table.edges[0] - edge) <= JUMP_ATOL
    for b in (edge - 2 * JUMP_ATOL, edge + 2 * JUMP_ATOL, edge - 1e-4, edge + 1e-4):
        exact = table._energy(b)
        assert_close(table.lookup(np.array([b]))[0, :N_PARTS].sum(), exact.E_J, rtol=2e-6)


def test_table_reward_is_the_exact_reward_to_the_table_error():
    exact, table = WeldingCellEnv(), WeldingCellEnv(evaluation="table")
    exact.reset(seed=0)
    table.reset(seed=0)
    rng = np.random.default_rng(4)
    err = table._tables.error_rel
    assert isinstance(table._tables, CellTables) and 0 < err < 1e-7
    for _ in range(20):
        a = rng.uniform(-1, 1, 4)
        _, r_exact, _, _, i_exact = exact.step(a)
        _, r_table, _, _, i_table = table.step(a)
        assert_close(r_table, r_exact, rtol=1e-7, what="reward")
        assert i_table.keys() == i_exact.keys()
        for key in ("beta", "period_s", "late", "brake_cycles", "feasible", "cycle_time_s"):
            assert_identical(i_table[key], i_exact[key], key)
