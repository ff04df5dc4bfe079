"""``python -m physics_sim``: run the simulator."""

from physics_sim.cli import main

main()
