"""``python -m energy_sim`` is the same as ``python -m energy_sim.run``."""

from energy_sim.cli import console_main

console_main()
