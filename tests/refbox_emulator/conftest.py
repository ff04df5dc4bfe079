"""The ``games`` fixture: every scenario test of rules-2016.md section 8 runs twice, with the
engine driven by direct calls (``direct``) and with the process shell driven over real
loopback sockets (``network``), with the same assertions."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.support.netgame import NetworkGames
from tests.support.refbox_harness import DirectGames, Games


@pytest.fixture(params=["direct", pytest.param("network", marks=pytest.mark.network)])
def games(request: pytest.FixtureRequest) -> Iterator[Games]:
    """A maker of scenario games (fresh, or at the exploration / production start states) in
    the mode of the parameter; the network mode's service, sockets and loop thread are
    closed afterwards whatever happens."""
    factory: Games = DirectGames() if request.param == "direct" else NetworkGames()
    try:
        yield factory
    finally:
        factory.close()
