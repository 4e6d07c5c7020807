"""``python -m energy_sim.run SCENARIO.yaml``: the command line of :mod:`energy_sim.cli`."""

from energy_sim.cli import console_main, main

__all__ = ("console_main", "main")

if __name__ == "__main__":
    console_main()
