"""What a hostile or broken peer cannot do to a receiver: invalid UTF-8, a handler that raises,
good frames before a bad header, unfinished frames held for ever, too many connections."""

from __future__ import annotations

import asyncio

import pytest

from tests.conftest import UNIT
from tests.support.netutil import eventually
from wireformat.codec import MessageCodec
from wireformat.errors import (
    InvalidString,
    ProtocolError,
    ResourceLimit,
    TruncatedFrame,
    UsageError,
)
from wireformat.frame import StreamDecoder, encode_frame
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    GameInfo_pb2,
    MachineReport_pb2,
    Team_pb2,
)
from wireformat.registry import default_registry
from wireformat.transport import Received, StreamConnection, StreamLimits, StreamServer
from wireformat.transport.common import Address
from wireformat.validation import invalid_string_field

pytestmark = pytest.mark.timeout(60)

# The one-line reproduction of the issue: a BeaconSignal whose team_name is b"Q\xac\xffQ".
BAD_BEACON = bytes.fromhex("020000000000001a07d000010a04080110001001220451acff512a02523130004001")
# SetGamePhase EXPLORATION, then a header announcing an empty payload (payload_size 0 < 4).
GOOD_PHASE = bytes.fromhex("020000000000000607d000160814")
BAD_HEADER = bytes.fromhex("0200000000000000")


def with_bytes(message: object, placeholder: str, raw: bytes) -> bytes:
    """The serialization of ``message`` with a placeholder string's bytes replaced."""
    data: bytes = message.SerializeToString()  # type: ignore[attr-defined]
    assert data.count(placeholder.encode()) == 1
    return data.replace(placeholder.encode(), raw)


# -- invalid UTF-8 ------------------------------------------------------------------------------
def test_the_issues_beacon_is_rejected_as_invalid_string() -> None:
    with pytest.raises(InvalidString, match="team_name"):
        MessageCodec().decode(BAD_BEACON)


@pytest.mark.parametrize(
    ("message", "path"),
    [
        (
            BeaconSignal_pb2.BeaconSignal(team_name="T", peer_name="XXXX", number=1, seq=1),
            "peer_name",
        ),
        (
            MachineReport_pb2.MachineReport(
                team_color=Team_pb2.CYAN,
                machines=[
                    MachineReport_pb2.MachineReportEntry(name="C-BS"),
                    MachineReport_pb2.MachineReportEntry(name="XXXX"),
                ],
            ),
            "machines[1].name",
        ),
        (GameInfo_pb2.GameInfo(known_teams=["Carologistics", "XXXX"]), "known_teams[1]"),
        (GameInfo_pb2.SetTeamName(team_name="XXXX", team_color=Team_pb2.MAGENTA), "team_name"),
    ],
    ids=["singular", "nested-repeated", "repeated", "set-team-name"],
)
def test_invalid_utf8_in_any_string_field_is_a_protocol_error(message: object, path: str) -> None:
    if isinstance(message, BeaconSignal_pb2.BeaconSignal):
        message.time.sec, message.time.nsec = 1, 0
    registry = default_registry()
    comp_id, msg_type = registry.key_of(message)  # type: ignore[arg-type]
    payload = with_bytes(message, "XXXX", b"\xc3\x28\xff\xfe")  # not UTF-8
    with pytest.raises(InvalidString) as caught:
        registry.parse(comp_id, msg_type, payload)
    assert path in str(caught.value)
    frame = encode_frame(comp_id, msg_type, payload)
    with pytest.raises(InvalidString):
        MessageCodec().decode(frame)
    # The same frame with valid multi-byte UTF-8 in that place is accepted.
    fine = registry.parse(comp_id, msg_type, with_bytes(message, "XXXX", "Üñ".encode()))
    assert invalid_string_field(fine) is None


# -- the stream decoder keeps what came before a bad header -------------------------------------
def test_stream_decoder_returns_good_frames_before_a_bad_header() -> None:
    decoder = StreamDecoder()
    frames = decoder.feed(GOOD_PHASE + BAD_HEADER)
    assert [(f.comp_id, f.msg_type) for f in frames] == [(2000, 22)]
    assert isinstance(decoder.failed, TruncatedFrame)
    with pytest.raises(TruncatedFrame):
        decoder.feed(GOOD_PHASE)


def test_stream_decoder_raises_when_the_bad_header_comes_first() -> None:
    decoder = StreamDecoder()
    with pytest.raises(TruncatedFrame):
        decoder.feed(BAD_HEADER + GOOD_PHASE)


class Recorder:
    def __init__(self) -> None:
        self.messages: list[Received] = []
        self.errors: list[ProtocolError] = []
        self.disconnects: list[str] = []

    def server(
        self, limits: StreamLimits | None = None, raise_on: type | None = None
    ) -> StreamServer:
        def on_message(_conn: StreamConnection, received: Received) -> None:
            if raise_on is not None and isinstance(received.message, raise_on):
                raise UnicodeDecodeError("utf-8", b"\xff", 0, 1, "a handler bug")
            self.messages.append(received)

        def on_error(error: ProtocolError, _peer: Address) -> None:
            self.errors.append(error)

        return StreamServer(
            0,
            "127.0.0.1",
            on_message=on_message,
            on_disconnect=lambda _c, reason: self.disconnects.append(reason),
            on_error=on_error,
            limits=limits or StreamLimits(),
        )


async def open_client(port: int) -> tuple[asyncio.StreamReader, asyncio.StreamWriter]:
    return await asyncio.open_connection("127.0.0.1", port)


async def closed_by_peer(reader: asyncio.StreamReader) -> bool:
    """True once the server closed the connection (EOF or reset)."""
    try:
        data = await asyncio.wait_for(reader.read(1024), 3 * UNIT)
    except (ConnectionResetError, BrokenPipeError):
        return True
    return data == b""


async def test_good_frame_and_bad_header_in_one_write_delivers_the_good_frame() -> None:
    seen = Recorder()
    async with seen.server() as server:
        reader, writer = await open_client(server.port)
        writer.write(GOOD_PHASE + BAD_HEADER)
        await writer.drain()
        assert await closed_by_peer(reader)
        await eventually(lambda: bool(seen.disconnects))
        assert [type(r.message).__name__ for r in seen.messages] == ["SetGamePhase"]
        assert isinstance(seen.errors[0], TruncatedFrame)
        writer.close()


async def test_a_raising_handler_costs_one_message_not_the_connection() -> None:
    seen = Recorder()
    async with seen.server(raise_on=GameInfo_pb2.SetTeamName) as server:
        _reader, writer = await open_client(server.port)
        codec = MessageCodec()
        name = GameInfo_pb2.SetTeamName(team_name="x", team_color=Team_pb2.CYAN)
        writer.write(codec.encode(name) + GOOD_PHASE)
        await writer.drain()
        await eventually(lambda: len(seen.messages) == 1)
        assert server.stats.errors["HandlerError"] == 1
        assert len(server.connections) == 1  # still open, still served
        writer.write(GOOD_PHASE)
        await writer.drain()
        await eventually(lambda: len(seen.messages) == 2)
        writer.close()


# -- limits -----------------------------------------------------------------------------------
async def test_an_unfinished_frame_times_out() -> None:
    seen = Recorder()
    async with seen.server(StreamLimits(partial_frame_timeout=0.2)) as server:
        reader, writer = await open_client(server.port)
        writer.write(GOOD_PHASE[:9])  # a header that announces more than arrives
        await writer.drain()
        assert await closed_by_peer(reader)
        await eventually(lambda: bool(seen.errors))
        assert isinstance(seen.errors[0], ResourceLimit)
        assert server.stats.errors["ResourceLimit"] == 1
        assert server.budget.held == 0
        writer.close()


async def test_a_completed_frame_stops_the_stall_timer() -> None:
    seen = Recorder()
    async with seen.server(StreamLimits(partial_frame_timeout=30.0)) as server:
        _reader, writer = await open_client(server.port)
        writer.write(GOOD_PHASE[:9])
        await writer.drain()
        await eventually(lambda: server.budget.held == 9)
        (conn,) = server.connections
        assert conn._stall_timer is not None
        writer.write(GOOD_PHASE[9:])
        await writer.drain()
        await eventually(lambda: len(seen.messages) == 1)
        assert conn._stall_timer is None and server.budget.held == 0
        writer.close()


async def test_unfinished_frames_share_one_budget_per_server() -> None:
    seen = Recorder()
    limits = StreamLimits(max_partial_bytes=1000)
    big_header = encode_frame(2000, 22, b"\x08" * 5000)[:8]  # announces 5 KB
    async with seen.server(limits) as server:
        _r1, w1 = await open_client(server.port)
        w1.write(big_header + b"\x00" * 592)  # 600 bytes held
        await w1.drain()
        await eventually(lambda: server.budget.held == 600)
        r2, w2 = await open_client(server.port)
        w2.write(big_header + b"\x00" * 592)  # 1200 would be over the cap
        await w2.drain()
        assert await closed_by_peer(r2)
        await eventually(lambda: server.budget.held == 600)
        assert len(server.connections) == 1
        assert server.stats.errors["ResourceLimit"] == 1
        w1.close()
        w2.close()
        await eventually(lambda: server.budget.held == 0)


async def test_connections_over_the_limit_are_closed_at_once() -> None:
    seen = Recorder()
    async with seen.server(StreamLimits(max_connections=2)) as server:
        clients = [await open_client(server.port) for _ in range(2)]
        await eventually(lambda: len(server.connections) == 2)
        reader, writer = await open_client(server.port)
        assert await closed_by_peer(reader)
        assert len(server.connections) == 2 and not seen.disconnects
        for _r, w in clients:
            w.write(GOOD_PHASE)
            await w.drain()
        await eventually(lambda: len(seen.messages) == 2)
        for _r, w in [*clients, (reader, writer)]:
            w.close()


def test_limits_reject_nonsense() -> None:
    with pytest.raises(UsageError):
        StreamLimits(max_connections=0)
    with pytest.raises(UsageError):
        StreamLimits(partial_frame_timeout=0)


async def test_a_legitimate_client_is_served_after_the_issues_frames() -> None:
    """Points 1 and 3 of the issue over a real socket: the bad beacon, then the two frames."""
    seen = Recorder()
    async with seen.server() as server:
        bad_reader, bad = await open_client(server.port)
        bad.write(encode_frame(2000, 1, BAD_BEACON[12:]))
        await bad.drain()
        await eventually(lambda: bool(seen.errors))
        assert isinstance(seen.errors[0], InvalidString)
        good_reader, good = await open_client(server.port)
        good.write(GOOD_PHASE)
        await good.drain()
        await eventually(lambda: len(seen.messages) == 1)
        for w in (bad, good):
            w.close()
        del bad_reader, good_reader
