"""Speed of the Gymnasium environments: env steps per second (issue 11 and 24 targets).

Targets: WeldingCell-v0 >= 1000 steps/s (goal >= 2000), CartesianAxis-v0 >= 5000;
the batched WeldingCell-v0 (``make_vec(..., vectorization_mode="vector_entry_point",
evaluation="table")``) >= 100 000 cycles/s at N = 1024 envs, printed as a ratio to
the single env of the same run, with its memory per env (tracemalloc: the batch's
state and one step's arrays, N = 1024 against N = 64) and the tables it shares;
with variability (``--draw-envs`` envs), the time per drawn timing and the rate
over 600-cycle episodes.
Each case steps a random policy (a seeded action sequence drawn beforehand) and
reports the median rate of ``--repeats`` runs. Beside the cell env it times the
four bare ``CellRobot.energy`` calls of one cycle, so that the env's own
overhead is the ratio of the two, and the same periods evaluated from an empty
segment cache (every segment of the programs run), for the cache's speed-up.
The machine is shared: figures vary between runs; the script prints them and
its verdicts and asserts nothing.

    python scripts/bench_env.py [--steps 1000] [--repeats 3] [--forward-steps 3]
                                [--draw-envs 64]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import energy_sim.envs  # noqa: F401  (registers the ids)

CELL_TARGET, CELL_GOAL, AXIS_TARGET = 1000.0, 2000.0, 5000.0
BATCH_TARGET, BATCH_N = 100_000.0, 1024


def batched_rate(env_id: str, n: int, steps: int, repeats: int, **kwargs) -> float:
    """Median cycles (env steps) per second of the batched env with ``n`` envs."""
    return batched_runs(env_id, n, steps, repeats, **kwargs)[0]


def batched_runs(
    env_id: str, n: int, steps: int, repeats: int, new_draws: bool = False, **kwargs
) -> tuple[float, float]:
    """(median cycles/s, median seconds per env of a reset) of the batched env with ``n``
    envs over ``repeats`` runs of ``steps`` random steps; ``new_draws``: each run
    resets with another seed first (with variability, every env draws a new timing)."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    env.step(env.action_space.sample())  # warm-up
    rates, resets = [], []
    for i in range(repeats):
        if new_draws:
            t = time.perf_counter()
            env.reset(seed=1 + i)
            resets.append((time.perf_counter() - t) / n)
        actions = rng.uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        rates.append(steps * n / (time.perf_counter() - t))
    env.close()
    return float(np.median(rates)), float(np.median(resets)) if resets else 0.0


def batched_draws(n: int, steps: int, repeats: int) -> dict[str, float]:
    """The batched welding cell with typical variability (per episode), ``n`` envs: the
    seconds per drawn timing (a reset of all n), the cycles/s between draws, and the
    rate over the registration's 600-cycle episodes (one draw per env per episode)."""
    r, d = batched_runs(
        "energy_sim/WeldingCell-v0",
        n,
        steps,
        repeats,
        new_draws=True,
        evaluation="table",
        variability=True,
        max_episode_steps=-1,  # no autoreset inside the timed steps
    )
    episode = 600  # energy_sim.envs.CELL_MAX_EPISODE_STEPS
    return {"draw_s": d, "stepping": r, "episodes": 1.0 / (1.0 / r + d / episode)}


def batch_memory(env_id: str, **kwargs) -> tuple[float, float]:
    """(bytes per env, shared bytes) of the batched env: the growth from N = 64 to
    N = 1024 of its state after a reset plus one step's peak, per env; and its tables."""
    import tracemalloc

    def make(n: int):
        return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)

    make(1).close()  # the process's shared tables built before either footprint

    def footprint(n: int) -> tuple[int, int]:
        tracemalloc.start()
        env = make(n)
        env.reset(seed=0)
        tracemalloc.reset_peak()
        env.step(env.action_space.sample())
        peak = tracemalloc.get_traced_memory()[1]  # the state and the step's arrays
        tracemalloc.stop()
        state = env.unwrapped
        tables = getattr(state, "_tables", None)
        shared = 0
        if tables is not None:
            shared = sum(
                a.nbytes for t in tables.tables for a in (t.beta, t.values, t._u, t._du, t._dy)
            )
        env.close()
        return peak, shared

    small, shared = footprint(64)
    large, _ = footprint(BATCH_N)
    return (large - small) / (BATCH_N - 64), float(shared)


def rate(env, steps: int, repeats: int, seed: int = 0, new_draws: bool = False) -> float:
    """Median env steps per second over ``repeats`` runs of ``steps`` random steps.

    ``new_draws``: reset each run with another seed, so that the variability
    draws new timings (nothing cached from an earlier run).
    """
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    env.step(env.action_space.sample())  # warm-up: compiled kernels, the timing's cache
    out = []
    for i in range(repeats):
        # new random actions every run: none repeats an earlier one (no memoised period)
        actions = rng.uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32)
        env.reset(seed=seed + 1 + i if new_draws else seed)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        out.append(steps / (time.perf_counter() - t))
    return float(np.median(out))


def paired_cell_rates(env, steps: int, repeats: int, seed: int = 0) -> dict[str, float]:
    """Env steps/s, bare cycles/s (n CellRobot.energy calls) and the reference, interleaved.

    The same β per cycle for all three (uniform over the action range, T_b = 5 s);
    each repeat times the env, then the bare calls, then the same periods on period
    models with an empty segment cache (every segment run), so that all see the
    same load.
    Returns the medians over the repeats, and of the per-repeat ratios.
    """
    rng = np.random.default_rng(seed)
    cell = env.base_cell
    tm, robots = cell.timing, cell.robots
    env.reset(seed=seed)
    env.step(env.action_space.sample())
    env_rates, bare_rates, ref_rates = [], [], []
    for _ in range(repeats):
        actions = rng.uniform(-1, 1, (steps, env.n_robots)).astype(np.float32)  # new ones
        betas = np.array([env.applied_values(a)[: env.n_robots] for a in actions]).tolist()
        env.reset(seed=seed)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        env_rates.append(steps / (time.perf_counter() - t))
        for fn, rates in ((_fused, bare_rates), (_stages, ref_rates)):
            t = time.perf_counter()
            for b in betas:
                for k, r in enumerate(robots):
                    fn(r, b[k], tm)
            rates.append(steps / (time.perf_counter() - t))
    e, b, r = (np.array(x) for x in (env_rates, bare_rates, ref_rates))
    return {
        "env": float(np.median(e)),
        "bare": float(np.median(b)),
        "reference": float(np.median(r)),
        "overhead": float(np.median(b / e)) - 1.0,
        "speedup": float(np.median(b / r)),
    }


def _fused(robot, beta, tm):
    return robot.energy(beta, 5.0, tm)


def _stages(robot, beta, tm):
    warm = robot.timed(tm)
    cold = warm.with_fans(warm.fans)  # the same arrays, an empty segment cache
    return cold.evaluate(robot.home_plan(beta, 5.0, tm))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--forward-steps", type=int, default=3, help="steps of the forward env (0: skip it)"
    )
    ap.add_argument(
        "--draw-envs",
        type=int,
        default=64,
        help="envs of the batched cell with variability (each reset draws them all)",
    )
    args = ap.parse_args(argv)
    steps, rep = max(args.steps, 1), max(args.repeats, 1)
    cell = gym.make("energy_sim/WeldingCell-v0").unwrapped
    paired = paired_cell_rates(cell, steps, rep)
    r_env, bare = paired["env"], paired["bare"]
    print(f"{'case':58s} {'steps/s':>10s}  verdict")

    def verdict(r: float) -> str:
        met = (
            "goal met" if r >= CELL_GOAL else ("target met" if r >= CELL_TARGET else "BELOW target")
        )
        return f"{met} (target {CELL_TARGET:.0f}, goal {CELL_GOAL:.0f})"

    print(f"{'WeldingCell-v0, beta (T_b = 5 s)':58s} {r_env:10.0f}  {verdict(r_env)}")
    print(
        f"{'  physics alone: 4 CellRobot.energy per cycle':58s} {bare:10.0f}  "
        f"env overhead {100 * paired['overhead']:.0f} % of the physics (paired runs)"
    )
    print(
        f"{'  the same periods from an empty segment cache':58s} "
        f"{paired['reference']:10.0f}  segment cache {paired['speedup']:.1f}x faster (paired runs)"
    )
    # the batched env (issue 24): cycles/s as a ratio to the single env of this run
    few_steps = max(steps // 10, 20)
    single_table = rate(
        gym.make("energy_sim/WeldingCell-v0", evaluation="table").unwrapped, steps, rep
    )
    name = 'WeldingCell-v0, evaluation="table", single env'
    print(f"{name:58s} {single_table:10.0f}  {single_table / r_env:.2f}x the exact single env")
    for n in (64, BATCH_N):
        r = batched_rate("energy_sim/WeldingCell-v0", n, few_steps, rep, evaluation="table")
        met = ("target met" if r >= BATCH_TARGET else "BELOW target") if n == BATCH_N else ""
        name = f"WeldingCell-v0 batched, N = {n} (cycles/s)"
        print(
            f"{name:58s} {r:10.0f}  {r / r_env:.0f}x the exact single env {met}"
            + (f" (target {BATCH_TARGET:.0f})" if met else "")
        )
    n_draw = max(args.draw_envs, 1)
    drawn = batched_draws(n_draw, few_steps, rep)
    name = f"WeldingCell-v0 batched, N = {n_draw}, variability (cycles/s)"
    print(
        f"{name:58s} {drawn['episodes']:10.0f}  {drawn['episodes'] / r_env:.1f}x the exact "
        f"single env over 600-cycle episodes: {1000 * drawn['draw_s']:.0f} ms per drawn "
        f"timing, {drawn['stepping']:.0f} cycles/s between draws"
    )
    per_env, shared = batch_memory("energy_sim/WeldingCell-v0", evaluation="table")
    print(
        f"{'  memory':58s} {per_env:10.0f}  bytes per env (state and one step's arrays); "
        f"tables shared by all envs {shared / 1e6:.1f} MB"
    )
    const = gym.make("energy_sim/WeldingCell-v0").unwrapped
    const.reset(seed=0)
    a = np.zeros(const.n_robots, dtype=np.float32)
    t = time.perf_counter()
    for _ in range(steps):
        const.step(a)
    r = steps / (time.perf_counter() - t)
    name = "WeldingCell-v0, one repeated action (memoised periods)"
    print(f"{name:58s} {r:10.0f}  (a deterministic policy or a scheduler)")
    brake = gym.make("energy_sim/WeldingCell-v0", brake_delay="action").unwrapped
    r = rate(brake, steps, rep)
    print(f"{'WeldingCell-v0, beta and T_b':58s} {r:10.0f}  {verdict(r)}")
    few = max(steps // 50, 5)  # per-cycle re-timing is slow: fewer steps
    for name, v in (
        ("WeldingCell-v0, variability per episode (t_t, standstills)", "episode"),
        ("WeldingCell-v0, variability per cycle (t_t only)", "cycle-tt"),
        ("WeldingCell-v0, variability per cycle (t_t, standstills)", "cycle"),
    ):
        kw = {"transfer_time_s": (4.0, 8.0), "resample": "cycle" if v != "episode" else "episode"}
        if v != "cycle-tt":
            kw["standstill_scale"] = (0.8, 1.25)
        env = gym.make("energy_sim/WeldingCell-v0", variability=kw).unwrapped
        n = few if v == "cycle" else steps
        r = rate(env, n, rep, new_draws=True)
        print(f"{name:58s} {r:10.0f}  (informative; off by default)")
    for name, kw, n in (
        ("CartesianAxis-v0, closed form", {}, 5 * steps),
        ("CartesianAxis-v0, MuJoCo simulation", {"energy_model": "simulation"}, few),
    ):
        env = gym.make("energy_sim/CartesianAxis-v0", **kw).unwrapped
        r = rate(env, n, rep)
        verdict = (
            ("target met" if r >= AXIS_TARGET else "BELOW target") if not kw else "informative"
        )
        print(f"{name:58s} {r:10.0f}  {verdict} (target {AXIS_TARGET:.0f})")
    axis_single = rate(gym.make("energy_sim/CartesianAxis-v0").unwrapped, 5 * steps, rep)
    r = batched_rate("energy_sim/CartesianAxis-v0", BATCH_N, few_steps, rep)
    name = f"CartesianAxis-v0 batched, N = {BATCH_N} (round trips/s)"
    print(f"{name:58s} {r:10.0f}  {r / axis_single:.0f}x the single env (closed form)")
    if args.forward_steps > 0:  # a whole MuJoCo run of the 49.7 s cycle per step
        env = gym.make("energy_sim/WeldingCell-v0", dynamics="forward").unwrapped
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, (args.forward_steps, env.n_robots)).astype(np.float32)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        wall = (time.perf_counter() - t) / len(actions)
        period = env.cell.timing.t_gc_s + env.cell.timing.t_t_s
        name = 'WeldingCell-v0, dynamics="forward" (one cycle in MuJoCo)'
        print(
            f"{name:58s} {1 / wall:10.2f}  {wall:.2f} s per step: {period / wall:.0f}x real time "
            "(informative)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
