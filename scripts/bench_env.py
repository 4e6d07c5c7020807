"""Speed of the Gymnasium environments: env steps per second (issue 11 targets).

Targets: WeldingCell-v0 >= 1000 steps/s (goal >= 2000), CartesianAxis-v0 >= 5000.
Each case steps a random policy (a seeded action sequence drawn beforehand) and
reports the median rate of ``--repeats`` runs. Beside the cell env it times the
four bare ``CellRobot.energy`` calls of one cycle, so that the env's own
overhead is the ratio of the two. The machine is shared: figures vary between
runs; the script prints them and its verdicts and asserts nothing.

    python scripts/bench_env.py [--steps 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import energy_sim.envs  # noqa: F401  (registers the ids)

CELL_TARGET, CELL_GOAL, AXIS_TARGET = 1000.0, 2000.0, 5000.0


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


def paired_cell_rates(env, steps: int, repeats: int, seed: int = 0) -> tuple[float, float, float]:
    """Env steps/s, bare cycles/s (n CellRobot.energy calls) and their ratio, interleaved.

    The same β per cycle for both (uniform over the action range, T_b = 5 s);
    each repeat times the env, then the bare calls, so that both see the same
    load; the medians over the repeats are returned.
    """
    rng = np.random.default_rng(seed)
    cell = env.base_cell
    tm, robots = cell.timing, cell.robots
    env.reset(seed=seed)
    env.step(env.action_space.sample())
    env_rates, bare_rates = [], []
    for _ in range(repeats):
        actions = rng.uniform(-1, 1, (steps, env.n_robots)).astype(np.float32)  # new ones
        betas = np.array([env.applied_values(a)[: env.n_robots] for a in actions])
        env.reset(seed=seed)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        env_rates.append(steps / (time.perf_counter() - t))
        t = time.perf_counter()
        for b in betas:
            for k, r in enumerate(robots):
                r.energy(float(b[k]), 5.0, tm)
        bare_rates.append(steps / (time.perf_counter() - t))
    ratio = float(np.median(np.array(bare_rates) / np.array(env_rates)))
    return float(np.median(env_rates)), float(np.median(bare_rates)), ratio


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    steps, rep = max(args.steps, 1), max(args.repeats, 1)
    cell = gym.make("energy_sim/WeldingCell-v0").unwrapped
    r_env, bare, ratio = paired_cell_rates(cell, steps, rep)
    print(f"{'case':58s} {'steps/s':>10s}  verdict")

    def verdict(r: float) -> str:
        met = (
            "goal met" if r >= CELL_GOAL else ("target met" if r >= CELL_TARGET else "BELOW target")
        )
        return f"{met} (target {CELL_TARGET:.0f}, goal {CELL_GOAL:.0f})"

    print(f"{'WeldingCell-v0, beta (T_b = 5 s)':58s} {r_env:10.0f}  {verdict(r_env)}")
    print(
        f"{'  physics alone: 4 CellRobot.energy per cycle':58s} {bare:10.0f}  "
        f"env overhead {100 * (ratio - 1):.0f} % of the physics (paired runs)"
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
