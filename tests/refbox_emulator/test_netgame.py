"""The network mode of the scenario harness: robots keyed like a real team, the direct game
replayed exactly over the sockets, and everything closed afterwards."""

from __future__ import annotations

import threading

import pytest

from refbox_emulator import Channel
from tests.support.netgame import NetworkGames
from wireformat.msgs.llsf_msgs import MachineReport_pb2

pytestmark = [pytest.mark.timeout(60), pytest.mark.network]


def test_network_games_are_keyed_like_a_real_team_and_replay_the_direct_game() -> None:
    threads = set(threading.enumerate())
    games = NetworkGames()
    try:
        g = games.exploration()  # checks that the start state is the direct one exactly
        for side in (g.net.service.peers, g.net.peers):
            assert side[Channel.CYAN].crypto.enabled  # Carologistics: AES-128-CBC
            assert not side[Channel.MAGENTA].crypto.enabled  # Solidus has no key
        g.run_for(1.1)
        assert g.sent(MachineReport_pb2.MachineReportInfo, Channel.CYAN)
        assert g.sent(MachineReport_pb2.MachineReportInfo, Channel.MAGENTA)
        assert g.net.decode_errors() == {}
    finally:
        games.close()
    assert set(threading.enumerate()) == threads  # the loop thread is gone ...
    assert not g.net.tcp.connected and not g.net.service.server.connections  # ... sockets too
