"""The referee-box process under the frames of issue 16, on real loopback sockets: each is
dropped and counted, and a legitimate client is still served afterwards, in exact simulator
time (nothing here depends on the machine's speed)."""

from __future__ import annotations

import time
from collections.abc import AsyncIterator

import pytest
import structlog
from google.protobuf.message import Message

from refbox_emulator import Channel
from refbox_emulator.engine import MAX_TEAM_NAME, team_name_problem
from tests.support.netgame import NetGame, sim_time_sync, start_net_game, wait_for
from wireformat.frame import encode_frame
from wireformat.msgs.llsf_msgs import (
    GameInfo_pb2,
    GameState_pb2,
    MachineReport_pb2,
    Team_pb2,
)

pytestmark = [pytest.mark.timeout(120), pytest.mark.asyncio(loop_factories=["asyncio"])]

# Issue 16's frames, byte for byte.
BAD_BEACON = bytes.fromhex("020000000000001a07d000010a04080110001001220451acff512a02523130004001")
SYNC_2_POW_62 = bytes.fromhex("020000000000001907d001470a0c088080808080808080401000150000803f1800")
PHASE_EXPLORATION = bytes.fromhex("020000000000000607d000160814")
EMPTY_PAYLOAD_HEADER = bytes.fromhex("0200000000000000")


@pytest.fixture
async def game() -> AsyncIterator[NetGame]:
    g = await start_net_game()
    try:
        yield g
    finally:
        await g.close()


def send_raw_udp(game: NetGame, channel: Channel, data: bytes) -> None:
    """Bytes from the channel's robot peer, counted as sent so that ``settle`` waits for them."""
    peer = game.peers[channel]
    assert peer._transport is not None
    peer._transport.sendto(data, (peer.host, peer.send_port))
    peer.stats.sent += 1


def send_raw_tcp(game: NetGame, data: bytes, frames: int) -> None:
    conn = game.tcp._conn
    assert conn is not None and conn._transport is not None
    conn._transport.write(data)
    game.tcp.stats.sent += frames


def with_bad_utf8(message: Message, placeholder: str = "XXXX") -> bytes:
    data = message.SerializeToString()
    assert data.count(placeholder.encode()) == 1
    return data.replace(placeholder.encode(), b"\xff\xfeQ\xac")


async def assert_still_served(game: NetGame, name: str = "Carologistics") -> None:
    """The clock runs, GameState goes out on the public channel, TCP control takes effect."""
    before = game.box.flow.game_time
    await game.send_tcp(GameInfo_pb2.SetTeamName(team_name=name, team_color=Team_pb2.CYAN))
    await game.send_tcp(GameState_pb2.SetGameState(state=GameState_pb2.GameState.RUNNING))
    seen = len(game.udp_inbox[Channel.PUBLIC])
    await game.advance(1.2)
    state = await wait_for(game.udp_inbox[Channel.PUBLIC][seen:], GameState_pb2.GameState)
    assert state.team_cyan == name
    assert game.box.flow.game_time > before


async def test_invalid_utf8_beacons_on_every_channel_are_dropped(game: NetGame) -> None:
    send_raw_udp(game, Channel.PUBLIC, BAD_BEACON)
    send_raw_udp(game, Channel.CYAN, BAD_BEACON)
    await game.settle()
    errors = game.decode_errors()
    assert errors["refbox public: InvalidString"] == 1
    assert errors["refbox cyan: InvalidString"] == 1
    await assert_still_served(game)


async def test_invalid_utf8_over_tcp_is_dropped(game: NetGame) -> None:
    report = MachineReport_pb2.MachineReport(team_color=Team_pb2.CYAN)
    report.machines.add(name="XXXX")
    set_name = GameInfo_pb2.SetTeamName(team_name="XXXX", team_color=Team_pb2.CYAN)
    data = b"".join(
        encode_frame(*game.service.server.codec.registry.key_of(m), with_bad_utf8(m))
        for m in (report, set_name)
    )
    send_raw_tcp(game, data, frames=2)
    await game.settle()
    assert game.service.server.stats.errors["InvalidString"] == 2
    assert game.box.team_names[Team_pb2.CYAN] == ""
    await assert_still_served(game)


async def test_absurd_sim_times_are_dropped(game: NetGame) -> None:
    await game.advance(1.0)
    send_raw_tcp(game, SYNC_2_POW_62, frames=1)
    await game.settle()
    assert game.service.clock.now() == pytest.approx(1.0)
    for absurd in (1e12, 1.0 + 60.5):  # beyond the range, then a jump over the 60 s bound
        game.tcp.send(sim_time_sync(absurd))
    await game.settle()
    assert game.service.clock.now() == pytest.approx(1.0)
    await assert_still_served(game)
    assert game.box.flow.game_time < 5.0


async def test_frames_before_a_bad_header_take_effect(game: NetGame) -> None:
    send_raw_tcp(game, PHASE_EXPLORATION + EMPTY_PAYLOAD_HEADER, frames=2)
    await game.settle()
    assert game.box.flow.phase.name == "EXPLORATION"


@pytest.mark.parametrize("name", ["\x00" * 200, "\uffff" * 200, "A" * (MAX_TEAM_NAME + 1)])
async def test_nonsense_team_names_are_ignored_and_keep_the_channel_keyed(
    game: NetGame, name: str
) -> None:
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    assert game.service.peers[Channel.CYAN].crypto.enabled
    await game.send_tcp(GameInfo_pb2.SetTeamName(team_name=name, team_color=Team_pb2.CYAN))
    assert game.box.team_names[Team_pb2.CYAN] == "Carologistics"
    assert game.service.peers[Channel.CYAN].crypto.enabled
    assert team_name_problem(name) is not None


async def test_reasonable_team_names_are_accepted() -> None:
    for name in ("Carologistics", "GRIPS", "Solidus 2", "Füchse", "", "A" * MAX_TEAM_NAME):
        assert team_name_problem(name) is None


async def test_a_flood_of_100000_bad_datagrams_writes_few_log_lines(game: NetGame) -> None:
    """Fed to the service's public peer as the socket would (no socket: 100,000 datagrams
    on loopback would overflow the receive buffer and test the kernel instead)."""
    peer = game.service.peers[Channel.PUBLIC]
    started = time.monotonic()
    with structlog.testing.capture_logs() as logs:
        for i in range(100_000):
            peer.datagram_received(BAD_BEACON[: 12 + i % 20], ("127.0.0.1", 40000))
        elapsed = time.monotonic() - started
        game.service.warnings.flush()
    assert sum(peer.stats.errors.values()) == 100_000
    lines = [e for e in logs if e["event"].startswith("dropped frame")]
    interval = game.service.warnings.interval
    # the burst, one count per interval that passed, one at the flush
    assert len(lines) <= game.service.warnings.burst + elapsed / interval + 2
    assert sum(e.get("suppressed", 0) for e in lines) + game.service.warnings.burst == 100_000
    print(f"100,000 bad datagrams in {elapsed:.2f} s -> {len(lines)} log lines")
    await assert_still_served(game)


async def test_control_messages_over_udp_write_few_log_lines(game: NetGame) -> None:
    """The engine's warnings about dropped input (here SetGamePhase over UDP, TCP only) are
    rate-limited like the transport's: 10,000 of them, a handful of lines."""
    peer = game.service.peers[Channel.PUBLIC]
    with structlog.testing.capture_logs() as logs:
        for _ in range(10_000):
            peer.datagram_received(PHASE_EXPLORATION, ("127.0.0.1", 40000))
        game.service.engine_warnings.flush()
    lines = [e for e in logs if e["event"].startswith("TCP-only message received by UDP")]
    assert len(lines) <= game.service.engine_warnings.burst + 3
    assert sum(e.get("suppressed", 0) for e in lines) + game.service.engine_warnings.burst == 10_000
    assert all("peer" not in e for e in lines)
    assert game.box.flow.phase.name == "PRE_GAME"
    await assert_still_served(game)
