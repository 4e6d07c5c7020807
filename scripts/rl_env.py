"""Reinforcement learning on WeldingCell-v0 with stable-baselines3 (an example, not run in CI).

SAC learns β per robot (T_b = 5 s) for a cell whose process standstills and
transfer time vary per episode (``variability``), with a late penalty of 5 kJ
per second of delay (about the cell's mean power) so that slowing a robot
past β_min does not pay. It prints the mean cycle energy of the trained
policy against the cell study's O5 on the nominal cell. Needs the ``rl``
extra (``pip install "energy_sim[rl]"``, which brings PyTorch).

    python scripts/rl_env.py [--timesteps 20000] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import energy_sim.envs  # noqa: F401  (registers the ids)

VARIABILITY = {"standstill_scale": (0.9, 1.1), "transfer_time_s": (5.0, 7.0)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--timesteps", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        from stable_baselines3 import SAC
    except ImportError:
        print(
            'rl_env: error: needs stable-baselines3: pip install "energy_sim[rl]"', file=sys.stderr
        )
        return 2
    from energy_sim.cell.study import run_cell_study

    kwargs = {"brake_delay": 5.0, "late_penalty_kJ_per_s": 5.0, "max_episode_steps": 50}
    env = gym.make("energy_sim/WeldingCell-v0", variability=VARIABILITY, **kwargs)
    model = SAC("MlpPolicy", env, seed=args.seed, verbose=0)
    model.learn(total_timesteps=args.timesteps)
    test = gym.make("energy_sim/WeldingCell-v0", **kwargs)  # the nominal cell
    obs, _ = test.reset(seed=args.seed)
    energies = []
    for _ in range(20):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, _, _, info = test.step(action)
        energies.append(info["cell_energy_kJ"])
    O5 = run_cell_study(test.unwrapped.base_cell).cell_energy_J("O5") / 1000
    e = float(np.mean(energies))
    print(f"SAC after {args.timesteps} cycles: {e:.3f} kJ per cycle, O5 {O5:.3f} kJ")
    print(f"  gap to O5: {100 * (e - O5) / O5:+.2f} %, beta = {np.round(info['beta'], 3).tolist()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
