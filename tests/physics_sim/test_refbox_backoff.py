"""The simulator's reconnection to a referee box that went away (restarted, link cut): attempts at
most a second apart, so that the link is back within about a second of the referee box listening
again (the refbox-restart drill's 5 s bound; the transport's default backoff caps at 5 s)."""

from __future__ import annotations

import itertools

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub, World
from physics_sim.service import REFBOX_BACKOFF, SimService, SimServiceSettings


def test_the_refbox_link_retries_at_most_a_second_apart() -> None:
    hub = SimulationHub(World(SimConfig(seed=5)), HubConfig(mode=ClockMode.PACED, speed=1.0))
    settings = SimServiceSettings(robot_host="127.0.0.1", robot_port=0, refbox_port=1)
    service = SimService(hub, settings)
    assert service.refbox is not None and service.refbox.backoff is REFBOX_BACKOFF
    delays = list(itertools.islice(REFBOX_BACKOFF.delays(), 20))
    assert delays[0] <= 0.1 and max(delays) == 1.0
