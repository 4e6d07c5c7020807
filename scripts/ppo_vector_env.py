"""PPO on the batched WeldingCell-v0: N cells per step, the learning curve against O5.

A CleanRL-style PPO (one file: a Gaussian policy and a value network, clipped
surrogate, generalised advantage estimation, minibatch epochs), written with
PyTorch, trained on ``gymnasium.make_vec("energy_sim/WeldingCell-v0", num_envs=N,
vectorization_mode="vector_entry_point", evaluation="table")``: each robot's β of
the move home (T_b = 5 s, Meike's O5 setting), on time by construction. Every
``--eval-every`` updates the deterministic policy (the mean action) runs one
cycle of the exact environment (``evaluation="exact"``), so the curve is the
cell's true energy, not the table's; the run stops at ``--cycles`` training
cycles or after ``--minutes``. It prints the final energy against the cell
study's O1 and O5 — the gap to O5 in % of O5's energy and in % of O5's saving
over O1 — and draws the curve as a PNG.

A cycle carries no state into the next (each is the periodic steady state of
its timing): the problem is a bandit, so the default discount is 0 (the
advantage of an action is its own cycle's reward against the value); ``--gamma``
sets another. Needs PyTorch (``pip install ".[rl]"`` brings it); not run in CI.

    python scripts/ppo_vector_env.py [--num-envs 64] [--cycles 400000] [--minutes 10]
        [--seed 0] [--png ppo_learning_curve.png]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import energy_sim.envs  # noqa: F401  (registers the ids)

ENV_ID = "energy_sim/WeldingCell-v0"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--cycles", type=int, default=400_000, help="training cycles (env steps)")
    ap.add_argument("--minutes", type=float, default=10.0, help="wall-time budget")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rollout", type=int, default=32, help="steps per env per update")
    ap.add_argument("--epochs", type=int, default=10)
    ap.add_argument("--minibatches", type=int, default=8)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.0)
    ap.add_argument("--gae-lambda", type=float, default=0.95)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--eval-every", type=int, default=2, help="updates between evaluations")
    ap.add_argument("--png", type=Path, default=Path("ppo_learning_curve.png"))
    args = ap.parse_args(argv)
    try:
        import torch
        from torch import nn
    except ImportError:
        print('ppo_vector_env: error: needs PyTorch: pip install ".[rl]"', file=sys.stderr)
        return 2
    from energy_sim.cell.study import run_cell_study

    t_start = time.perf_counter()
    torch.manual_seed(args.seed)
    N, T = args.num_envs, args.rollout
    envs = gym.make_vec(
        ENV_ID, num_envs=N, vectorization_mode="vector_entry_point", evaluation="table"
    )
    probe = gym.make(ENV_ID).unwrapped  # the exact evaluation of the greedy policy
    probe.reset(seed=args.seed)
    study = run_cell_study(probe.base_cell)
    E_O1, E_O5 = (study.cell_energy_J(s) / 1000.0 for s in ("O1", "O5"))
    obs_high = torch.as_tensor(envs.single_observation_space.high.ravel(), dtype=torch.float32)
    n_obs = obs_high.numel()
    n_act = int(np.prod(envs.single_action_space.shape))

    def mlp(out: int, std: float) -> nn.Sequential:
        layers = [nn.Linear(n_obs, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, out)]
        for layer in layers:
            if isinstance(layer, nn.Linear):  # orthogonal initialisation, as CleanRL's
                nn.init.orthogonal_(layer.weight, np.sqrt(2) if layer is not layers[-1] else std)
                nn.init.zeros_(layer.bias)
        return nn.Sequential(*layers)

    actor, critic = mlp(n_act, 0.01), mlp(1, 1.0)
    log_std = nn.Parameter(torch.full((n_act,), -0.5))
    params = [*actor.parameters(), *critic.parameters(), log_std]
    optimiser = torch.optim.Adam(params, lr=args.lr, eps=1e-5)

    def features(obs) -> torch.Tensor:
        x = torch.as_tensor(np.asarray(obs).reshape(len(obs), -1), dtype=torch.float32)
        return x / obs_high  # each column on [0, 1]

    def greedy_energy() -> float:
        """The mean action's cycle in the exact env [kJ]."""
        obs, _ = probe.reset(seed=args.seed)
        with torch.no_grad():
            a = actor(features(obs[None]))[0].clamp(-1.0, 1.0).numpy()
        return float(-probe.step(a)[1])

    obs, _ = envs.reset(seed=args.seed)
    envs.action_space.seed(args.seed)
    curve: list[tuple[int, float, float]] = [(0, time.perf_counter() - t_start, greedy_energy())]
    cycles, update = 0, 0
    budget = 60.0 * args.minutes
    while cycles < args.cycles and time.perf_counter() - t_start < budget:
        X = torch.zeros((T, N, n_obs))
        A = torch.zeros((T, N, n_act))
        logp = torch.zeros((T, N))
        rew = torch.zeros((T, N))
        done = torch.zeros((T, N))
        values = torch.zeros((T, N))
        for t in range(T):
            x = features(obs)
            with torch.no_grad():
                mean, v = actor(x), critic(x).squeeze(-1)
                dist = torch.distributions.Normal(mean, log_std.exp())
                a = dist.sample()
            obs, r, term, trunc, _ = envs.step(a.clamp(-1.0, 1.0).numpy())
            X[t], A[t], values[t] = x, a, v
            logp[t] = dist.log_prob(a).sum(-1)
            # the reward in % of O5's energy above O5 (~-2 ... 0): values of order 1
            rew[t] = torch.as_tensor((r + E_O5) / (0.01 * E_O5), dtype=torch.float32)
            done[t] = torch.as_tensor(term | trunc, dtype=torch.float32)
        cycles += T * N
        with torch.no_grad():  # generalised advantage estimation
            last_v = critic(features(obs)).squeeze(-1)
            adv = torch.zeros((T, N))
            gae = torch.zeros(N)
            for t in reversed(range(T)):
                nxt = last_v if t == T - 1 else values[t + 1]
                delta = rew[t] + args.gamma * nxt * (1.0 - done[t]) - values[t]
                gae = delta + args.gamma * args.gae_lambda * (1.0 - done[t]) * gae
                adv[t] = gae
            ret = adv + values
        b = T * N
        bx, ba, blogp = X.reshape(b, -1), A.reshape(b, -1), logp.reshape(b)
        badv, bret = adv.reshape(b), ret.reshape(b)
        size = b // args.minibatches
        for _ in range(args.epochs):
            for idx in torch.randperm(b).split(size):
                dist = torch.distributions.Normal(actor(bx[idx]), log_std.exp())
                ratio = (dist.log_prob(ba[idx]).sum(-1) - blogp[idx]).exp()
                adv_mb = (badv[idx] - badv[idx].mean()) / (badv[idx].std() + 1e-8)
                surrogate = torch.max(
                    -adv_mb * ratio, -adv_mb * ratio.clamp(1 - args.clip, 1 + args.clip)
                ).mean()
                v_loss = 0.5 * ((critic(bx[idx]).squeeze(-1) - bret[idx]) ** 2).mean()
                optimiser.zero_grad()
                (surrogate + 0.5 * v_loss).backward()
                nn.utils.clip_grad_norm_(params, 0.5)
                optimiser.step()
        update += 1
        if update % args.eval_every == 0:
            curve.append((cycles, time.perf_counter() - t_start, greedy_energy()))
    if curve[-1][0] != cycles:
        curve.append((cycles, time.perf_counter() - t_start, greedy_energy()))
    envs.close()
    wall = time.perf_counter() - t_start
    E = curve[-1][2]
    gap_pct = 100.0 * (E - E_O5) / E_O5
    saving_pct = 100.0 * (E_O1 - E) / (E_O1 - E_O5)
    with torch.no_grad():
        x = features(probe.reset(seed=args.seed)[0][None])
        beta = probe.applied_values(actor(x)[0].clamp(-1, 1).numpy())
    print(
        f"PPO on {N} batched envs: {cycles} cycles, {update} updates in {wall / 60:.1f} min "
        f"({cycles / wall:.0f} cycles/s with the learning)"
    )
    print(f"  greedy policy: {E:.3f} kJ per cycle (exact env); O5 {E_O5:.3f} kJ, O1 {E_O1:.3f} kJ")
    print(
        f"  gap to O5: {gap_pct:+.3f} % of O5's energy; {saving_pct:.1f} % of O5's saving over O1"
    )
    print(f"  beta = {np.round(beta, 4).tolist()}, O5's beta_opt = {_o5_betas(study)}")
    for pct in (2.0, 0.1):
        first = next((row for row in curve if 100.0 * (row[2] - E_O5) / E_O5 <= pct), None)
        when = "never" if first is None else f"after {first[0]} cycles, {first[1]:.0f} s"
        print(f"  within {pct:g} % of O5: {when}")
    _plot(curve, E_O1, E_O5, args.png, N)
    print(f"  learning curve: {args.png}")
    return 0


def _o5_betas(study) -> list[float]:
    """The cell study's β_opt per robot at T_b = 5 s (O5)."""
    return [round(float(r.beta_opt[5.0].beta), 4) for r in study.robots]


def _plot(curve, E_O1: float, E_O5: float, png: Path, N: int) -> None:
    """Two panels over the training cycles: the greedy policy's cell energy with O1 and
    O5, and its gap to O5 in % of O5's energy (log scale; the 2 % line of issue 24)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = np.array(curve)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    top.plot(c[:, 0], c[:, 2], marker=".", label="PPO, greedy policy (exact env)")
    top.axhline(E_O5, color="k", ls="--", label=f"O5 (cell study) {E_O5:.2f} kJ")
    top.axhline(E_O1, color="0.5", ls=":", label=f"O1 {E_O1:.2f} kJ")
    top.set_ylabel("cell energy per cycle [kJ]")
    top.set_title(f"PPO on the batched WeldingCell-v0 ({N} envs per step)")
    top.legend()
    gap = np.maximum(100.0 * (c[:, 2] - E_O5) / E_O5, 1e-4)
    bottom.semilogy(c[:, 0], gap, marker=".")
    bottom.axhline(2.0, color="r", ls="--", label="2 % of O5")
    bottom.set_xlabel("training cycles")
    bottom.set_ylabel("gap to O5 [% of O5]")
    bottom.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
