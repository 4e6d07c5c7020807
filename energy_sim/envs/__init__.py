"""Gymnasium environments over the energy models (docs/envs.md).

Importing this package registers, by string entry point (no environment
module is imported until one is made):

* ``energy_sim/WeldingCell-v0`` — :class:`~energy_sim.envs.welding_cell.WeldingCellEnv`:
  per production cycle, each robot's override ratio β (and brake delay T_b);
  reward −(cell energy) [kJ];
* ``energy_sim/CartesianAxis-v0`` — :class:`~energy_sim.envs.cartesian_axis.CartesianAxisEnv`:
  per round trip, the move time T and t1/T of the Carabin axis; reward
  −(energy) [J].

::

    import gymnasium as gym
    import energy_sim.envs  # noqa: F401  (registers the ids)

    env = gym.make("energy_sim/WeldingCell-v0")
    # or, without the import: gym.make("energy_sim.envs:energy_sim/WeldingCell-v0")

``import energy_sim`` alone imports neither this package nor gymnasium.
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

WELDING_CELL_ID = "energy_sim/WeldingCell-v0"
CARTESIAN_AXIS_ID = "energy_sim/CartesianAxis-v0"
#: Cycles per WeldingCell-v0 episode: about one 8 h shift of the bundled cell
#: (8 · 3600 s / 49.7 s ≈ 580).
CELL_MAX_EPISODE_STEPS = 600
#: Round trips per CartesianAxis-v0 episode (an estimate: ~5 min of the axis at T ≈ 1.4 s).
AXIS_MAX_EPISODE_STEPS = 100

if WELDING_CELL_ID not in gym.registry:
    gym.register(
        id=WELDING_CELL_ID,
        entry_point="energy_sim.envs.welding_cell:WeldingCellEnv",
        vector_entry_point="energy_sim.envs.vector:make_vector_env",
        max_episode_steps=CELL_MAX_EPISODE_STEPS,
    )
if CARTESIAN_AXIS_ID not in gym.registry:
    gym.register(
        id=CARTESIAN_AXIS_ID,
        entry_point="energy_sim.envs.cartesian_axis:CartesianAxisEnv",
        vector_entry_point="energy_sim.envs.vector:make_axis_vector_env",
        max_episode_steps=AXIS_MAX_EPISODE_STEPS,
    )

_EXPORTS = {
    "WeldingCellEnv": "energy_sim.envs.welding_cell",
    "CartesianAxisEnv": "energy_sim.envs.cartesian_axis",
    "ProductionVariability": "energy_sim.cell.variability",
}

__all__ = ("CARTESIAN_AXIS_ID", "WELDING_CELL_ID", *_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'energy_sim.envs' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
