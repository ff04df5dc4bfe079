"""The UDP broadcast peer on real loopback sockets, under both loops."""

from __future__ import annotations

import socket

import pytest

from tests.support.netutil import eventually, free_udp_port
from tests.support.wire_samples import game_state
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher
from wireformat.errors import CryptoModeMismatch, FrameTooLarge, ProtocolError
from wireformat.msgs.llsf_msgs import AttentionMessage_pb2
from wireformat.transport import BroadcastPeer, Received, local_ipv4_addresses
from wireformat.transport.common import Address

pytestmark = pytest.mark.timeout(30)
KEY = "randomkey"
BROADCAST = "127.255.255.255"


class Inbox:
    def __init__(self) -> None:
        self.messages: list[Received] = []
        self.errors: list[tuple[ProtocolError, Address]] = []

    def peer(self, host: str, send_port: int, recv_port: int, **kwargs: object) -> BroadcastPeer:
        return BroadcastPeer(
            host,
            send_port,
            recv_port,
            on_message=self.messages.append,
            on_error=lambda e, a: self.errors.append((e, a)),
            **kwargs,  # type: ignore[arg-type]
        )


async def test_local_mode_pair_exchanges_messages_both_ways() -> None:
    pa, pb = free_udp_port(), free_udp_port()
    ia, ib = Inbox(), Inbox()
    async with ia.peer("127.0.0.1", pb, pa) as a, ib.peer("127.0.0.1", pa, pb) as b:
        a.send(game_state(1))
        b.send(game_state(2))
        await eventually(lambda: len(ia.messages) == 1 and len(ib.messages) == 1)
    assert ib.messages[0].message == game_state(1)
    assert ia.messages[0].message == game_state(2)
    assert ib.messages[0].source[1] == pa  # sent from the receive socket: source port = recv port
    assert a.stats.sent == 1 and b.stats.received == 1


async def test_crypto_on_off_and_rekey_at_run_time() -> None:
    pa, pb = free_udp_port(), free_udp_port()
    ia, ib = Inbox(), Inbox()
    async with ia.peer("127.0.0.1", pb, pa) as a, ib.peer("127.0.0.1", pa, pb) as b:
        a.send(game_state(1))  # both plaintext
        await eventually(lambda: len(ib.messages) == 1)
        assert ib.messages[-1].cipher is Cipher.NONE

        a.set_crypto(CryptoSettings(KEY))  # only the sender switched: dropped, and counted
        a.send(game_state(2))
        await eventually(lambda: len(ib.errors) == 1)
        assert isinstance(ib.errors[0][0], CryptoModeMismatch)
        assert b.stats.errors["CryptoModeMismatch"] == 1

        b.set_crypto(CryptoSettings(KEY))  # both keyed
        a.send(game_state(3))
        await eventually(lambda: len(ib.messages) == 2)
        assert ib.messages[-1].message == game_state(3)
        assert ib.messages[-1].cipher is Cipher.AES_128_CBC

        a.set_crypto(CryptoSettings("other key", Cipher.AES_256_CBC))  # re-keyed on one side only
        a.send(game_state(4))
        await eventually(lambda: len(ib.errors) == 2)
        b.set_crypto(CryptoSettings("other key", Cipher.AES_128_ECB))  # any cipher is accepted
        a.send(game_state(5))
        await eventually(lambda: len(ib.messages) == 3)
        assert ib.messages[-1].cipher is Cipher.AES_256_CBC

        a.set_crypto(None)  # and off again
        b.set_crypto(CryptoSettings())
        a.send(game_state(6))
        await eventually(lambda: len(ib.messages) == 4)
        assert ib.messages[-1].message == game_state(6)


async def test_oversize_datagram_is_refused_before_sending() -> None:
    pa, pb = free_udp_port(), free_udp_port()
    inbox = Inbox()
    async with inbox.peer("127.0.0.1", pb, pa) as a:
        a.set_crypto(CryptoSettings(KEY))
        with pytest.raises(FrameTooLarge, match="1024"):
            a.send(AttentionMessage_pb2.AttentionMessage(message="x" * 1000))
        assert a.stats.sent == 0


async def test_own_messages_are_filtered_unless_switched_off() -> None:
    port = free_udp_port()
    inbox = Inbox()
    async with inbox.peer("127.0.0.1", port, port) as peer:  # same-port mode, sends to itself
        peer.send(game_state(1))
        await eventually(lambda: peer.stats.own == 1)  # heard back, and not delivered
        assert inbox.messages == [] and inbox.errors == []
        peer.filter_self = False
        peer.send(game_state(2))
        await eventually(lambda: len(inbox.messages) == 1)
        assert inbox.messages[0].message == game_state(2)


async def test_three_programs_of_one_team_on_one_host_all_receive_a_broadcast() -> None:
    """Team channel in local mode: every robot program listens on the same port (4441 in the
    default setup); the referee box broadcasts to it from its own receive port (4446)."""
    team_port, refbox_port = free_udp_port(), free_udp_port()
    inboxes = [Inbox() for _ in range(3)]
    robots = [
        i.peer("127.0.0.1", refbox_port, team_port, crypto=CryptoSettings(KEY)) for i in inboxes
    ]
    refbox = Inbox().peer(BROADCAST, team_port, refbox_port, crypto=CryptoSettings(KEY))
    for peer in (*robots, refbox):
        await peer.start()
    try:
        refbox.send(game_state(7))
        await eventually(lambda: all(len(i.messages) == 1 for i in inboxes))
        assert all(i.messages[0].message == game_state(7) for i in inboxes)
        assert all(i.errors == [] for i in inboxes)
    finally:
        for peer in (*robots, refbox):
            peer.close()


def test_local_addresses_include_loopback() -> None:
    assert "127.0.0.1" in local_ipv4_addresses()


@pytest.mark.asyncio(loop_factories=["asyncio"])
async def test_drain_takes_in_every_waiting_datagram_at_once_in_order() -> None:
    """The event loop hands a datagram socket one datagram per round; ``drain`` takes in all
    that are waiting, before the loop runs again (the referee box does this before a tick)."""
    port = free_udp_port()
    inbox = Inbox()
    codec = MessageCodec()
    async with inbox.peer("127.0.0.1", free_udp_port(), port) as peer:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as raw:
            for sec in (1, 2, 3):  # on loopback, sendto queues at the receiver at once
                raw.sendto(codec.encode(game_state(sec)), ("127.0.0.1", port))
            raw.sendto(b"garbage", ("127.0.0.1", port))
            assert peer.drain() == 4  # no await in between: the loop has not run
        assert [r.message for r in inbox.messages] == [game_state(s) for s in (1, 2, 3)]
        assert len(inbox.errors) == 1 and peer.drain() == 0
