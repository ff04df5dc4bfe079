"""A referee-box process shell on real loopback sockets, driven like a team and a simulator.

Time is the simulator's: the service waits for SimTimeSync and the test advances it over TCP,
so every game time is exact and nothing depends on the machine's speed.

* :class:`NetGame` (async): the running service, one TCP client (referee + simulator) and one
  robot-side broadcast peer per channel, with a barrier (:meth:`NetGame.settle`) that waits
  until everything sent either way has arrived and been handled.
* :class:`NetworkGame` (sync): the scenario interface of ``refbox_harness.GameBase`` on top of
  a NetGame that runs in a background event-loop thread, so that the scenarios of
  rules-2016.md section 8 run unchanged over the network (:class:`NetworkGames` makes them).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import threading
from collections import defaultdict
from collections.abc import Coroutine, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

from google.protobuf.message import Message

from field_model import RulesProfile, Team
from refbox_emulator import (
    ALL_TCP,
    Channel,
    Destination,
    EmulatorConfig,
    FromUdp,
    Origin,
    Phase,
    RefereeBox,
    TcpClient,
)
from refbox_emulator.game_state import TIMED_PHASES
from refbox_emulator.service import RefboxService
from refbox_emulator.settings import PeerSettings, RefboxSettings
from tests.conftest import UNIT
from tests.support.netutil import eventually, free_udp_port
from tests.support.refbox_harness import (
    MAX_CLOCK,
    SHELL,
    TICK,
    GameBase,
    exploration_game,
    f16_config,
    next_tick,
    production_game,
    ticks_for,
)
from wireformat.codec import CryptoSettings
from wireformat.msgs.llsf_msgs import GameInfo_pb2, GameState_pb2, SimTimeSync_pb2
from wireformat.transport import BroadcastPeer, Received, StreamClient, TransportStats

M = TypeVar("M", bound=Message)
T = TypeVar("T")

ROBOT_KEYS = {"Carologistics": "randomkey"}
"""The team keys the robots are configured with (a team without a key talks plaintext)."""
SYNC_SPAN = 5.0
"""Seconds of simulator time sent before waiting for the refbox's output to arrive: keeps
the datagrams in flight (a few per second and channel) far below what a UDP receive buffer
holds, so none is lost on loopback."""
TCP_DESTINATION = ALL_TCP
"""What a TCP client receives is recorded as sent to ALL_TCP (it cannot tell frames sent
to every client from frames sent to it alone)."""


def sim_time_sync(sim_time: float) -> SimTimeSync_pb2.SimTimeSync:
    """A SimTimeSync for ``sim_time`` in whole nanoseconds (the double the refbox gets back
    from it is ``sim_time`` exactly for every 40 ms tick time)."""
    sync = SimTimeSync_pb2.SimTimeSync(real_time_factor=1.0, paused=False)
    sync.sim_time.sec, sync.sim_time.nsec = divmod(round(sim_time * 1e9), 1_000_000_000)
    return sync


def _arrived(stats: TransportStats) -> int:
    """Frames a transport took in: accepted or dropped with an error."""
    return stats.received + sum(stats.errors.values())


@dataclass
class NetGame:
    """The running service, one TCP client (referee + simulator), and one robot-side peer per
    channel that records what arrives."""

    service: RefboxService
    tcp: StreamClient
    peers: dict[Channel, BroadcastPeer]
    udp_inbox: dict[Channel, list[Message]] = field(default_factory=lambda: defaultdict(list))
    udp_errors: dict[Channel, list[str]] = field(default_factory=lambda: defaultdict(list))
    tcp_inbox: list[Message] = field(default_factory=list)
    received: list[tuple[Destination, Message]] = field(default_factory=list)
    """Everything received by the TCP client and the robot peers, in arrival order."""
    sim_time: float = 0.0

    @property
    def box(self) -> RefereeBox:
        return self.service.engine

    async def send_tcp(self, message: Message) -> None:
        """Send over TCP and wait until the refbox has handled it and its output arrived."""
        self.tcp.send(message)
        await self.settle()

    async def send_udp(self, channel: Channel, message: Message) -> None:
        """Send from the channel's robot peer; wait as :meth:`send_tcp` does."""
        self.peers[channel].send(message)
        await self.settle()

    async def sync(self, times: Iterable[float]) -> None:
        """Send one SimTimeSync per time (one refbox tick each), settling after every
        :data:`SYNC_SPAN` seconds and at the end."""
        settled_at = self.sim_time
        for sim_time in times:
            self.sim_time = sim_time
            self.tcp.send(sim_time_sync(sim_time))
            if sim_time - settled_at >= SYNC_SPAN:
                await self.settle()
                settled_at = sim_time
        await self.settle()

    async def advance(self, seconds: float, step: float = 0.04) -> None:
        """Advance simulator time in steps (one refbox tick per step)."""
        end, times, now = self.sim_time + seconds, [], self.sim_time
        while now < end - 1e-9:
            now = round(min(end, now + step), 6)
            times.append(now)
        await self.sync(times)

    def _settled(self) -> bool:
        server, client = self.service.server.stats, self.tcp.stats
        refbox = {ch: peer.stats for ch, peer in self.service.peers.items()}
        robots = {ch: peer.stats for ch, peer in self.peers.items()}
        return (
            _arrived(server) >= client.sent  # every frame we sent has been handled ...
            and all(_arrived(refbox[ch]) >= robots[ch].sent for ch in Channel)
            and _arrived(client) >= server.sent  # ... and everything it sent has arrived
            and all(_arrived(robots[ch]) >= refbox[ch].sent for ch in Channel)
        )

    def counters(self) -> str:
        server, client = self.service.server.stats, self.tcp.stats
        parts = [f"tcp out {client.sent}/{_arrived(server)} in {server.sent}/{_arrived(client)}"]
        for ch in Channel:
            refbox, robot = self.service.peers[ch].stats, self.peers[ch].stats
            parts.append(
                f"{ch.value} out {robot.sent}/{_arrived(refbox)} in {refbox.sent}/{_arrived(robot)}"
            )
        return ", ".join(parts)

    async def settle(self, timeout: float = 5 * UNIT) -> None:
        """Wait until the refbox has handled every frame and datagram sent to it, and the TCP
        client and robot peers have taken in everything it sent (the service is idle then:
        with ``wait_for_simulator`` nothing ticks on its own). Fails if anything is missing
        after ``timeout`` seconds (a lost datagram, say)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        spins = 0
        while not self._settled():
            if loop.time() > deadline:
                raise AssertionError(f"network did not settle: {self.counters()}")
            spins += 1
            await asyncio.sleep(0 if spins < 200 else 0.001)

    def decode_errors(self) -> dict[str, int]:
        """Frames some side had to drop (e.g. a crypto mismatch), by where and why."""
        errors: dict[str, int] = {}
        named = [("refbox tcp", self.service.server.stats), ("client tcp", self.tcp.stats)]
        for ch in Channel:
            named += [
                (f"refbox {ch.value}", self.service.peers[ch].stats),
                (f"robot {ch.value}", self.peers[ch].stats),
            ]
        for name, stats in named:
            for error, count in stats.errors.items():
                errors[f"{name}: {error}"] = count
        return errors

    def robot_crypto(self, channel: Channel, key: str | None) -> None:
        self.peers[channel].set_crypto(CryptoSettings(key) if key else None)

    async def close(self) -> None:
        try:
            await self.tcp.close()
        finally:
            for peer in self.peers.values():
                peer.close()
            await self.service.close()


async def start_net_game(
    config: EmulatorConfig | None = None, rules: RulesProfile | None = None
) -> NetGame:
    ports = {ch: (free_udp_port(), free_udp_port()) for ch in Channel}
    settings = RefboxSettings(
        tcp_host="127.0.0.1",
        tcp_port=0,
        public=PeerSettings(send_port=ports[Channel.PUBLIC][0], recv_port=ports[Channel.PUBLIC][1]),
        cyan=PeerSettings(send_port=ports[Channel.CYAN][0], recv_port=ports[Channel.CYAN][1]),
        magenta=PeerSettings(
            send_port=ports[Channel.MAGENTA][0], recv_port=ports[Channel.MAGENTA][1]
        ),
        wait_for_simulator=True,
    )
    service = RefboxService(RefereeBox(config or EmulatorConfig(), rules), settings)
    await service.start()
    inbox: dict[Channel, list[Message]] = defaultdict(list)
    errors: dict[Channel, list[str]] = defaultdict(list)
    received: list[tuple[Destination, Message]] = []
    peers: dict[Channel, BroadcastPeer] = {}
    tcp: StreamClient | None = None
    try:
        for ch, (refbox_send, refbox_recv) in ports.items():
            # a robot mirrors the refbox's pair: it listens where the refbox sends
            def on_message(r: Received, ch: Channel = ch) -> None:
                inbox[ch].append(r.message)
                received.append((ch, r.message))

            def on_error(e: Exception, a: object, ch: Channel = ch) -> None:
                errors[ch].append(type(e).__name__)

            peer = BroadcastPeer(
                "127.0.0.1", refbox_recv, refbox_send, on_message=on_message, on_error=on_error
            )
            await peer.start()
            peers[ch] = peer
        tcp_inbox: list[Message] = []

        def on_tcp_message(r: Received) -> None:
            tcp_inbox.append(r.message)
            received.append((TCP_DESTINATION, r.message))

        tcp = StreamClient("127.0.0.1", service.server.port, on_message=on_tcp_message)
        await tcp.start()
        await tcp.wait_connected(2 * UNIT)
        game = NetGame(service, tcp, peers, inbox, errors, tcp_inbox, received)
        await eventually(lambda: len(service.server.connections) == 1)
        await game.settle()  # VersionInfo and GameInfo of the connect have arrived
    except BaseException:
        if tcp is not None:
            await tcp.close()
        for peer in peers.values():
            peer.close()
        await service.close()
        raise
    return game


async def wait_for(inbox: list[Message], cls: type[Message], timeout: float = 3.0) -> Message:
    """The first message of type cls that arrives in inbox (looking at what is there too)."""
    seen = 0
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout * UNIT
    while loop.time() < deadline:
        for message in inbox[seen:]:
            if isinstance(message, cls):
                return message
        seen = len(inbox)
        await asyncio.sleep(0.01)
    raise AssertionError(f"no {cls.DESCRIPTOR.full_name} arrived")


# -- the scenarios' synchronous interface over the network ------------------------------------


class LoopThread:
    """A default asyncio event loop running in a daemon thread; :meth:`run` runs a coroutine
    on it and waits for the result."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._serve, name="netgame-loop", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        asyncio.set_event_loop(self.loop)
        self.loop.run_forever()

    def run(self, coro: Coroutine[Any, Any, T], timeout: float = 60 * UNIT) -> T:
        future = asyncio.run_coroutine_threadsafe(coro, self.loop)
        try:
            return future.result(timeout)
        except TimeoutError:
            future.cancel()
            raise

    def close(self) -> None:
        """Cancel what is left on the loop, stop it, join the thread, close the loop."""
        if self.loop.is_closed():
            return
        with contextlib.suppress(Exception):
            self.run(_cancel_others(), timeout=10 * UNIT)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(10 * UNIT)
        if not self._thread.is_alive():
            self.loop.close()


async def _cancel_others() -> None:
    me = asyncio.current_task()
    tasks = [t for t in asyncio.all_tasks() if t is not me]
    for task in tasks:
        task.cancel()
    await asyncio.gather(*tasks, return_exceptions=True)


class NetworkGame(GameBase):
    """A scenario game played over real sockets against the running service.

    Control, simulator messages and time (SimTimeSync) go over TCP, team messages over the
    robot-side UDP peer of the channel the origin names (AES-128-CBC once the team's channel
    is keyed; the robot switches when SetTeamName names a team it has a key for). Every call
    returns only when the network has settled, so the engine is idle whenever the scenario
    reads its state; what the refbox sent is what the TCP client and the robot peers
    received. The clock takes exactly the values of the direct :class:`Game`, so both modes
    play bit-identical games.
    """

    def __init__(
        self,
        loop: LoopThread,
        config: EmulatorConfig | None = None,
        rules: RulesProfile | None = None,
    ) -> None:
        self._loop = loop
        self.net = loop.run(start_net_game(config or f16_config(), rules))
        self.now = 0.0
        self._seen = len(self.net.received)
        self._closed = False

    @property
    def box(self) -> RefereeBox:
        """The engine inside the in-process service (read it only between calls: idle)."""
        return self.net.service.engine

    # -- messages --------------------------------------------------------------------------

    def send(self, msg: Message, origin: Origin = SHELL) -> None:
        self._loop.run(self._send(msg, origin))

    async def _send(self, msg: Message, origin: Origin) -> None:
        net = self.net
        if isinstance(origin, TcpClient):
            if origin != SHELL:
                raise ValueError(f"only one TCP client on the network, not {origin}")
            await net.send_tcp(msg)
            if isinstance(msg, GameInfo_pb2.SetTeamName):
                # The robots of a team they have a key for switch to it (as when the public
                # GameState shows their team); the refbox re-keyed on handling the message.
                net.robot_crypto(Channel.of(Team(msg.team_color)), ROBOT_KEYS.get(msg.team_name))
            elif (
                isinstance(msg, GameState_pb2.SetGameState)
                and msg.state == GameState_pb2.GameState.INIT
            ):
                for channel in (Channel.CYAN, Channel.MAGENTA):
                    net.robot_crypto(channel, None)
        else:
            assert isinstance(origin, FromUdp)
            await net.send_udp(origin.channel, msg)  # the source host is the loopback address
        self._check_clean()

    def _check_clean(self) -> None:
        errors = self.net.decode_errors()
        assert not errors, f"frames dropped on the network: {errors}"

    # -- clock -----------------------------------------------------------------------------

    def _advance(self, times: Sequence[float]) -> None:
        if times:
            self._loop.run(self.net.sync(times))
            self.now = times[-1]
            self._check_clean()

    def tick(self) -> None:
        self._advance([next_tick(self.now)])

    def run_for(self, seconds: float) -> None:
        self._advance(ticks_for(self.now, seconds))

    def run_until(self, game_time: float, phase: Phase | None = None) -> None:
        """As :meth:`Game.run_until`, tick for tick; ticks that cannot reach the condition
        yet (the game time is known to need more of them) are sent in batches."""
        while True:
            flow = self.box.flow
            if not ((phase is not None and flow.phase is not phase) or flow.game_time < game_time):
                return
            if self.now > MAX_CLOCK or not flow.running or flow.phase not in TIMED_PHASES:
                # Neither game time nor phase can change by ticking any more.
                raise AssertionError("game does not get there")
            times, now = [], self.now
            for _ in range(self._ticks_before(game_time, phase)):
                now = next_tick(now)
                times.append(now)
            self._advance(times)

    def _ticks_before(self, game_time: float, phase: Phase | None) -> int:
        """Ticks (at least one) after which the run_until condition certainly still holds:
        game time grows by one TICK per tick, and the phase changes only at its end."""
        flow, rules = self.box.flow, self.box.rules
        ends = {
            Phase.SETUP: rules.setup_duration,
            Phase.EXPLORATION: rules.exploration_duration,
            Phase.PRODUCTION: rules.overtime_end if flow.overtime else rules.production_duration,
        }
        horizon = ends[flow.phase] - flow.game_time
        if phase is None or flow.phase is phase:
            horizon = min(horizon, game_time - flow.game_time)
        return max(1, math.floor(horizon / TICK) - 2)

    # -- observation -----------------------------------------------------------------------

    def sent(self, kind: type[M], destination: Destination | None = None) -> list[M]:
        """Messages of ``kind`` received since the last clear: on a robot peer for a channel,
        by the TCP client for ALL_TCP and TcpClient(1)."""
        if destination == SHELL:
            destination = TCP_DESTINATION
        return [
            message
            for dest, message in self.net.received[self._seen :]
            if isinstance(message, kind) and (destination is None or dest == destination)
        ]

    def clear(self) -> None:
        self._seen = len(self.net.received)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._loop.run(self.net.close())


class NetworkGames:
    """Makes the scenarios' games on the network; :meth:`close` stops all of them.

    Start states are really played (SetTeamName, RUNNING, 40 ms SimTimeSyncs through SETUP
    and EXPLORATION), and checked to be the direct start states exactly."""

    mode = "network"

    def __init__(self) -> None:
        self._loop: LoopThread | None = None
        self._games: list[NetworkGame] = []

    def new(
        self, config: EmulatorConfig | None = None, rules: RulesProfile | None = None
    ) -> NetworkGame:
        if self._loop is None:
            self._loop = LoopThread()
        game = NetworkGame(self._loop, config, rules)
        self._games.append(game)
        return game

    def exploration(self) -> NetworkGame:
        game = self.new()
        game.start()
        game.run_until(0.0, Phase.EXPLORATION)
        _same_start(game, exploration_game())
        game.clear()
        return game

    def production(self, at: float = 0.0) -> NetworkGame:
        game = self.new()
        game.start()
        game.run_until(0.0, Phase.PRODUCTION)
        if at > 0:
            game.run_until(at)
        _same_start(game, production_game(at))
        game.clear()
        return game

    def close(self) -> None:
        try:
            for game in self._games:
                with contextlib.suppress(Exception):
                    game.close()
        finally:
            if self._loop is not None:
                self._loop.close()


def _same_start(game: GameBase, direct: GameBase) -> None:
    """The network start state is the direct one: same clock, game time, phase, score."""
    flow, ref = game.box.flow, direct.box.flow
    got = (game.now, flow.phase, flow.game_time, flow.continuous_time, game.box.points)
    want = (direct.now, ref.phase, ref.game_time, ref.continuous_time, direct.box.points)
    assert got == want, f"network start state {got} is not the direct one {want}"
