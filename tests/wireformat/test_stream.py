"""TCP stream server and reconnecting client on real loopback sockets, under both loops."""

from __future__ import annotations

import asyncio
import socket

import pytest

from tests.conftest import UNIT
from tests.support.netutil import eventually
from wireformat.codec import MessageCodec
from wireformat.errors import ProtocolError, TruncatedFrame, UnknownMessageType
from wireformat.frame import encode_frame
from wireformat.msgs.llsf_msgs import GameInfo_pb2, GameState_pb2, Team_pb2
from wireformat.transport import (
    Backoff,
    NotConnected,
    Received,
    StreamClient,
    StreamConnection,
    StreamServer,
)
from wireformat.transport.common import Address

pytestmark = pytest.mark.timeout(30)


def team_name(name: str) -> GameInfo_pb2.SetTeamName:
    return GameInfo_pb2.SetTeamName(team_name=name, team_color=Team_pb2.CYAN)


def game_state(sec: int) -> GameState_pb2.GameState:
    msg = GameState_pb2.GameState(
        state=GameState_pb2.GameState.RUNNING, phase=GameState_pb2.GameState.SETUP
    )
    msg.game_time.sec, msg.game_time.nsec = sec, 0
    return msg


class Recorder:
    """Collects what a server sees."""

    def __init__(self) -> None:
        self.messages: list[tuple[StreamConnection, Received]] = []
        self.errors: list[tuple[ProtocolError, Address]] = []
        self.connects: list[StreamConnection] = []
        self.disconnects: list[str] = []

    def server(self, host: str = "127.0.0.1", port: int = 0) -> StreamServer:
        return StreamServer(
            port,
            host,
            on_message=lambda c, r: self.messages.append((c, r)),
            on_connect=self.connects.append,
            on_disconnect=lambda c, reason: self.disconnects.append(reason),
            on_error=lambda e, peer: self.errors.append((e, peer)),
        )


async def test_client_and_server_exchange_messages() -> None:
    seen = Recorder()
    async with seen.server() as server:
        got: list[Received] = []
        async with StreamClient("127.0.0.1", server.port, on_message=got.append) as client:
            await client.wait_connected(2 * UNIT)
            client.send(team_name("Carologistics"))
            await eventually(lambda: len(seen.messages) == 1)
            conn, received = seen.messages[0]
            assert received.message == team_name("Carologistics")
            conn.send(game_state(1))
            server.broadcast(game_state(2))
            await eventually(lambda: len(got) == 2)
            assert [r.message for r in got] == [game_state(1), game_state(2)]


class CountingWrites:
    """A transport that counts its writes (uvloop's transports cannot be patched)."""

    def __init__(self, transport: asyncio.Transport) -> None:
        self.transport = transport
        self.writes = 0

    def write(self, data: bytes) -> None:
        self.writes += 1
        self.transport.write(data)

    def __getattr__(self, name: str) -> object:
        return getattr(self.transport, name)


async def test_send_all_writes_messages_in_order_in_one_write() -> None:
    seen = Recorder()
    async with seen.server() as server:
        got: list[Received] = []
        async with StreamClient("127.0.0.1", server.port, on_message=got.append) as client:
            await client.wait_connected(2 * UNIT)
            client.send_all([team_name("A"), game_state(3), team_name("B")])
            client.send_all([])  # nothing: no error, no frame
            await eventually(lambda: len(seen.messages) == 3)
            assert [r.message for _c, r in seen.messages] == [
                team_name("A"), game_state(3), team_name("B"),
            ]  # fmt: skip
            conn = seen.messages[0][0]
            transport = conn._transport
            assert transport is not None
            counting = CountingWrites(transport)
            conn._transport = counting  # type: ignore[assignment]
            conn.send_all([game_state(4), game_state(5)])
            await eventually(lambda: len(got) == 2)
            assert [r.message for r in got] == [game_state(4), game_state(5)]
            assert counting.writes == 1 and client.stats.received == 2


async def test_dual_stack_server_accepts_ipv4_and_ipv6() -> None:
    if not socket.has_ipv6:
        pytest.skip("no IPv6 on this host")
    seen = Recorder()
    async with seen.server(host="::") as server:
        for host in ("127.0.0.1", "::1"):
            async with StreamClient(host, server.port, on_message=lambda r: None) as client:
                await client.wait_connected(2 * UNIT)
                client.send(team_name(host))
                await eventually(
                    lambda h=host: any(r.message.team_name == h for _, r in seen.messages)
                )


async def test_client_reconnects_with_capped_exponential_backoff() -> None:
    # Find a free port, then run the client against it while nothing listens.
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    delays: list[float] = []

    async def fake_sleep(delay: float) -> None:
        delays.append(delay)
        await asyncio.sleep(0.01)

    events: list[str] = []
    client = StreamClient(
        "127.0.0.1",
        port,
        on_message=lambda r: None,
        on_connect=lambda: events.append("connected"),
        on_disconnect=lambda reason: events.append("disconnected"),
        backoff=Backoff(initial=0.1, maximum=0.8, factor=2.0),
        sleep=fake_sleep,
    )
    await client.start()
    try:
        await eventually(lambda: len(delays) >= 6)
        assert delays[:6] == [0.1, 0.2, 0.4, 0.8, 0.8, 0.8]
        assert not client.connected and client.last_error
        with pytest.raises(NotConnected):
            client.send(team_name("x"))
        seen = Recorder()
        async with seen.server(port=port):
            await client.wait_connected(2 * UNIT)
            assert events == ["connected"]
            client.send(team_name("after"))
            await eventually(lambda: len(seen.messages) == 1)
            delays.clear()
        await eventually(lambda: events == ["connected", "disconnected"])
        assert not client.connected
        await eventually(lambda: len(delays) >= 1)
        assert delays[0] == 0.1  # a connection that worked resets the backoff
        async with seen.server(port=port):  # the server comes back: so does the client
            await client.wait_connected(2 * UNIT)
            assert events[-1] == "connected"
    finally:
        await client.close()


async def test_server_survives_garbage_and_mid_frame_disconnects() -> None:
    seen = Recorder()
    async with seen.server() as server:
        good = StreamClient("127.0.0.1", server.port, on_message=lambda r: None)
        await good.start()
        await good.wait_connected(2 * UNIT)
        # 1) a client sending garbage: a frame header with payload_size < 4
        _, w1 = await asyncio.open_connection("127.0.0.1", server.port)
        w1.write(bytes.fromhex("0200000000000002ffff") + b"\x00" * 64)
        await w1.drain()
        # 2) a client that disconnects in the middle of a frame
        _, w2 = await asyncio.open_connection("127.0.0.1", server.port)
        w2.write(MessageCodec().encode(team_name("half"))[:15])
        await w2.drain()
        w2.close()
        await eventually(lambda: len(seen.disconnects) >= 2)
        assert any(isinstance(e, TruncatedFrame) for e, _ in seen.errors)
        assert any("unfinished frame" in reason for reason in seen.disconnects)
        # the well-behaved client is still served
        good.send(team_name("still here"))
        await eventually(lambda: any(r.message.team_name == "still here" for _, r in seen.messages))
        assert good.connected
        w1.close()
        await good.close()


async def test_unknown_type_is_skipped_and_the_connection_stays_open() -> None:
    seen = Recorder()
    async with seen.server() as server:
        _reader, writer = await asyncio.open_connection("127.0.0.1", server.port)
        payload = team_name("Carologistics").SerializeToString()
        writer.write(encode_frame(2000, 999, payload) + encode_frame(2000, 82, payload))
        await writer.drain()
        await eventually(lambda: len(seen.messages) == 1)
        assert [type(e) for e, _ in seen.errors] == [UnknownMessageType]
        assert seen.disconnects == []
        writer.close()


async def test_frame_split_over_two_writes_200_ms_apart() -> None:
    seen = Recorder()
    async with seen.server() as server:
        _, writer = await asyncio.open_connection("127.0.0.1", server.port)
        frame = MessageCodec().encode(team_name("split"))
        writer.write(frame[:5])
        await writer.drain()
        await asyncio.sleep(0.2)
        assert seen.messages == []
        writer.write(frame[5:])
        await writer.drain()
        await eventually(lambda: len(seen.messages) == 1)
        writer.close()


async def test_client_closing_its_socket_is_reported_as_end_of_file() -> None:
    seen = Recorder()
    async with seen.server() as server:
        _, writer = await asyncio.open_connection("127.0.0.1", server.port)
        await eventually(lambda: len(seen.connects) == 1)
        writer.close()
        await eventually(lambda: seen.disconnects == ["end of file"])
        assert server.connections == set()


BIG = team_name("x" * 60_000)  # about 60 kB a frame: a few fill any socket buffer


async def test_closing_a_server_does_not_wait_for_a_peer_that_never_reads() -> None:
    seen = Recorder()
    server = seen.server()
    await server.start()
    stalled = socket.create_connection(("127.0.0.1", server.port))
    stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    try:
        await eventually(lambda: len(seen.connects) == 1)
        conn = seen.connects[0]
        for _ in range(100):  # 6 MB: far more than the kernel buffers, well under the drop limit
            conn.send(BIG)
        await asyncio.wait_for(server.close(), 10 * UNIT)  # liveness; before: forever
        assert conn.closed.done() and not conn.is_open
    finally:
        stalled.close()


async def test_closing_a_client_does_not_wait_for_a_server_that_never_reads() -> None:
    accepted: list[socket.socket] = []
    listener = socket.socket()
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # inherited by the accepted
    listener.bind(("127.0.0.1", 0))
    listener.listen()
    port = listener.getsockname()[1]
    client = StreamClient("127.0.0.1", port, on_message=lambda r: None)
    await client.start()
    try:
        await client.wait_connected(5 * UNIT)
        peer, _ = listener.accept()  # accepted, never read
        accepted.append(peer)
        for _ in range(200):  # 12 MB: far more than the kernel buffers, under the drop limit
            client.send(BIG)
        await asyncio.wait_for(client.close(), 10 * UNIT)
        assert not client.connected
    finally:
        for s in accepted:
            s.close()
        listener.close()
