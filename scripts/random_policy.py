"""Random-policy baseline of the Gymnasium environments: uniform actions over the action space.

For ``WeldingCell-v0`` it prints the mean and best cycle energy of a policy that
draws β per robot uniformly from [0.02, 1] (and, with ``--brake-action``, T_b
from [0.1, 30] s), how many of its cycles were late (β < β_min), and the
strategies O1 and O5 of the cell study beside them. For ``CartesianAxis-v0``
the mean and best round-trip energy against Carabin's optimum.

    python scripts/random_policy.py [--env cell|axis] [--steps 200] [--seed 0] [--brake-action]
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import energy_sim.envs  # noqa: F401  (registers the ids)


def run_cell(steps: int, seed: int, brake_action: bool) -> None:
    from energy_sim.cell.study import run_cell_study

    env = gym.make(
        "energy_sim/WeldingCell-v0", brake_delay="action" if brake_action else 5.0
    ).unwrapped
    env.reset(seed=seed)
    env.action_space.seed(seed)
    energy, late, excess = [], 0, []
    for _ in range(steps):
        _, _, _, _, info = env.step(env.action_space.sample())
        energy.append(info["cell_energy_kJ"])
        late += info["cycle_time_violation"]
        excess.append(info["cycle_time_excess_s"])
    study = run_cell_study(env.base_cell)
    O1, O5 = (study.cell_energy_J(s) / 1000 for s in ("O1", "O5"))
    e = np.array(energy)
    what = "beta and T_b" if brake_action else "beta (T_b = 5 s)"
    print(f"WeldingCell-v0, random {what}, {steps} cycles, seed {seed}")
    print(f"  mean cycle energy {e.mean():9.3f} kJ  ({100 * (e.mean() - O5) / O5:+.2f} % vs O5)")
    print(f"  best cycle energy {e.min():9.3f} kJ  ({100 * (e.min() - O5) / O5:+.2f} % vs O5)")
    print(
        f"  late cycles       {late:5d} of {steps}  ({100 * late / steps:.1f} %; "
        f"mean delay {np.mean(excess):.1f} s): the model charges only the late robot's own period"
    )
    print(f"  cell study: O1 {O1:.3f} kJ, O5 {O5:.3f} kJ")


def run_axis(steps: int, seed: int) -> None:
    env = gym.make("energy_sim/CartesianAxis-v0").unwrapped
    env.reset(seed=seed)
    env.action_space.seed(seed)
    energy = [env.step(env.action_space.sample())[4]["energy_J"] for _ in range(steps)]
    e = np.array(energy)
    print(f"CartesianAxis-v0 (trapezoidal), random (T, t1/T), {steps} round trips, seed {seed}")
    print(f"  mean round-trip energy {e.mean():8.3f} J, best {e.min():8.3f} J")
    print("  Carabin Table 2 optimum (T = 1.37 s, t1/T = 1/3): 137.87 J")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", choices=("cell", "axis"), default="cell")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--brake-action", action="store_true", help="cell: T_b in the action too")
    args = ap.parse_args(argv)
    if args.steps < 1:
        ap.error("--steps must be >= 1")
    if args.env == "cell":
        run_cell(args.steps, args.seed, args.brake_action)
    else:
        run_axis(args.steps, args.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
