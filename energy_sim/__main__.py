"""``python -m energy_sim`` is the same as ``python -m energy_sim.run``."""

from energy_sim.run import console_main

console_main()
