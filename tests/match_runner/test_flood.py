"""``rcll flood`` against the real processes: the referee box (TCP and three UDP channels), the
teamserver (robot port, public channel) and the simulator's robot port, each flooded on
loopback while its legitimate client goes on; every socket must count what it was sent, stay
up, keep its memory and serve its client: the full 100,000 frames per socket, as ``rcll flood``
runs by default (docs/hostile-input.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from match_runner.flood.cli import table
from match_runner.flood.run import FloodSettings, run_flood
from match_runner.flood.services import SOCKETS
from match_runner.flood.verdict import judge, rss_ok
from tests.conftest import UNIT

# one event loop: the services are processes, the flood's own loop does not matter
pytestmark = [
    pytest.mark.network,
    pytest.mark.timeout(600),
    pytest.mark.asyncio(loop_factories=["asyncio"]),
]

FRAMES = 100_000


async def test_every_socket_holds_under_a_flood(tmp_path: Path) -> None:
    settings = FloodSettings(
        run_dir=tmp_path,
        frames=FRAMES,
        seed=12,
        port_base=7340,
        stallers=200,
        stall_seconds=12.0,  # over the services' 10 s partial-frame timeout
        round_timeout=60 * UNIT,  # liveness only: every round must be answered
        startup_timeout=30 * UNIT,
    )
    report = await run_flood(settings, lambda name, done, total: None)
    print(table(report))
    assert [r.socket for r in report.sockets] == list(SOCKETS)
    services = {s.name: s for s in report.services}
    for result in report.sockets:
        verdict = judge(result, services[result.service])
        assert verdict.ok, (result.socket, verdict.problems)
        assert result.sent.total == FRAMES
    for service in report.services:
        assert service.exit_code == 0, service.name
        assert rss_ok(service), (service.name, service.rss_start, service.rss_settled)
