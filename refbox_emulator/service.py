"""The referee box as an asyncio process: a thin shell around :class:`RefereeBox`.

It owns the sockets (TCP server, public and team UDP peers) and the clock, feeds the engine
what arrives, ticks it, and carries out the effects it returns. Bad input from the network
never stops it: the transports drop and count it, the engine drops what the refbox would.

Two timings (``EmulatorConfig.behaviour``): the emulator's own, where a message is handled when
it arrives and a simulator's SimTimeSync ticks the game at once (echoed); and the real 2016-1
refbox's, where everything waits for the next 40 ms wall-time rule cycle
(:mod:`refbox_emulator.cycles`, with the re-fire quirk) and the periodic messages go by the wall
clock.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
import traceback
from pathlib import Path
from typing import Any

import structlog
from google.protobuf.message import Message

from refbox_emulator.clock import RefboxClock
from refbox_emulator.cycles import CycleInbox, sync_time
from refbox_emulator.engine import RefereeBox
from refbox_emulator.game_state import Phase
from refbox_emulator.loop_lag import LoopLag
from refbox_emulator.outgoing import (
    AllTcp,
    Channel,
    Effect,
    FromUdp,
    LogEntry,
    Outgoing,
    RekeyTeamChannel,
    TcpClient,
)
from refbox_emulator.settings import PeerSettings, RefboxSettings
from wireformat.codec import CryptoSettings
from wireformat.crypto import Cipher
from wireformat.errors import ProtocolError, UsageError
from wireformat.msgs.llsf_msgs import SimTimeSync_pb2
from wireformat.timestamps import exact_seconds
from wireformat.transport import (
    BroadcastPeer,
    Received,
    StreamConnection,
    StreamLimits,
    StreamServer,
)
from wireformat.transport.common import Address, format_address
from wireformat.transport.throttle import RateLimitedWarnings

log = structlog.get_logger("refbox")


class RefboxService:
    """Runs one referee box: ``await start()``, then ``await wait_closed()`` or ``close()``."""

    def __init__(
        self, engine: RefereeBox, settings: RefboxSettings, clock: RefboxClock | None = None
    ) -> None:
        self.engine = engine
        self.settings = settings
        self.clock = clock or RefboxClock(
            settings.speed,
            wait_for_simulator=settings.wait_for_simulator,
            max_sim_time=settings.max_sim_time,
            max_time_jump=settings.max_time_jump,
        )
        # Bad input is logged per peer: the first lines in full, then a count every 5 s.
        self.warnings = RateLimitedWarnings(lambda event, fields: log.warning(event, **fields))
        # The engine's warnings about what it drops (a control message over UDP, a prepare on
        # the wrong channel) come from peer input too: bounded the same way, per kind.
        self.engine_warnings = RateLimitedWarnings(
            lambda event, fields: log.warning(event, **_without_peer(fields))
        )
        self.server = StreamServer(
            settings.tcp_port,
            settings.tcp_host,
            on_message=self._on_tcp_message,
            on_connect=self._on_tcp_connect,
            on_disconnect=self._on_tcp_disconnect,
            on_error=self._on_protocol_error,
            limits=StreamLimits(
                partial_frame_timeout=settings.partial_frame_timeout,
                max_partial_bytes=settings.max_partial_bytes,
                max_connections=settings.max_connections,
            ),
        )
        self.peers: dict[Channel, BroadcastPeer] = {
            Channel.PUBLIC: self._peer(Channel.PUBLIC, settings.public),
            Channel.CYAN: self._peer(Channel.CYAN, settings.cyan),
            Channel.MAGENTA: self._peer(Channel.MAGENTA, settings.magenta),
        }
        self._clients: dict[StreamConnection, int] = {}
        self._by_id: dict[int, StreamConnection] = {}
        self._next_client = 1
        self._sim_clients: set[int] = set()
        self._tick_task: asyncio.Task[None] | None = None
        self.loop_lag = LoopLag()
        self._lag_task: asyncio.Task[None] | None = None
        self._closed = asyncio.Event()
        self._last_tick = float("-inf")
        self.game_over = asyncio.Event()
        self.real = engine.config.real
        self.inbox: CycleInbox[FromUdp | TcpClient] = CycleInbox()  # real-2016-1 only

    def _peer(self, channel: Channel, peer: PeerSettings) -> BroadcastPeer:
        def on_message(received: Received) -> None:
            self._feed(received.message, FromUdp(channel, str(received.source[0])))

        return BroadcastPeer(
            peer.host,
            peer.send_port,
            peer.recv_port,
            on_message=on_message,
            on_error=self._on_protocol_error,
        )

    # -- lifecycle ---------------------------------------------------------------------------
    async def start(self) -> None:
        await self.server.start()
        for peer in self.peers.values():
            await peer.start()
        if not self.clock.wait_for_simulator:
            # Waiting for a simulator, the first tick is at its first SimTimeSync: a tick at
            # the stand-still time 0 would make the engine count the jump to the simulator's
            # time (0 -> sim_time) as game time if the game was started before that sync.
            self._carry_out(self.engine.tick(self.clock.now()))
        self._tick_task = asyncio.get_running_loop().create_task(self._tick_loop())
        self._lag_task = asyncio.get_running_loop().create_task(self.loop_lag.run())
        log.info(
            "refbox started",
            tcp=f"{self.settings.tcp_host}:{self.server.port}",
            public=_ports(self.settings.public),
            cyan=_ports(self.settings.cyan),
            magenta=_ports(self.settings.magenta),
            seed=self.engine.config.seed,
        )

    async def close(self) -> None:
        if self._tick_task is not None:
            self._tick_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._tick_task
            self._tick_task = None
        if self._lag_task is not None:
            self._lag_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._lag_task
            self._lag_task = None
        for peer in self.peers.values():
            peer.close()
        await self.server.close()
        self.warnings.flush()
        self.engine_warnings.flush()
        self.write_report()
        self._closed.set()

    async def wait_closed(self) -> None:
        await self._closed.wait()

    # -- time --------------------------------------------------------------------------------
    async def _tick_loop(self) -> None:
        """Tick on the wall clock while no simulator drives the time; as the real refbox, run a
        rule cycle every tick whatever drives the time."""
        while True:
            await asyncio.sleep(self.settings.tick_period / self.clock.speed)
            if self.real or not (self.clock.sim_driven or self.clock.wait_for_simulator):
                try:
                    if self.real:
                        self._cycle()
                    self._tick(self.clock.now())
                except Exception as exc:  # a bug must not stop the clock for good
                    self.warnings.warn(
                        "tick",
                        "tick failed",
                        error=f"{type(exc).__name__}: {exc}",
                        traceback=traceback.format_exc(limit=8),
                    )

    def _cycle(self) -> None:
        """The real refbox's rule cycle: what arrived since the last one, re-fires included."""
        handled: set[int] = set()
        for message, origin in self.inbox.take():
            if isinstance(message, SimTimeSync_pb2.SimTimeSync):
                self.clock.follow_simulator(sync_time(message))
            elif id(message) in handled:
                log.info(
                    "message handled again in its cycle (re-fire)",
                    type=message.DESCRIPTOR.name, time=round(self.clock.now(), 3),
                )  # fmt: skip
            handled.add(id(message))
            self._carry_out(self.engine.handle(message, origin, self.clock.now()))

    def _tick(self, now: float) -> None:
        self._last_tick = now
        self._carry_out(self.engine.tick(now, time.time()))
        if self.engine.flow.phase is Phase.POST_GAME and not self.game_over.is_set():
            self.game_over.set()
            self.write_report()
            log.info("game over", points={t.name: p for t, p in self.engine.points.items()})

    # -- input -------------------------------------------------------------------------------
    def _feed(self, message: Message, origin: FromUdp | TcpClient) -> None:
        if self.real:
            self.inbox.add(message, origin)  # for the next rule cycle
            return
        self._carry_out(self.engine.handle(message, origin, self.clock.now()))

    def _on_tcp_connect(self, conn: StreamConnection) -> None:
        client = self._next_client
        self._next_client += 1
        self._clients[conn] = client
        self._by_id[client] = conn
        log.info("tcp client connected", client=client, peer=format_address(conn.peer))
        self._carry_out(self.engine.client_connected(client))

    def _on_tcp_disconnect(self, conn: StreamConnection, reason: str) -> None:
        client = self._clients.pop(conn, None)
        if client is None:
            return
        self._by_id.pop(client, None)
        self.engine.client_disconnected(client)
        log.info("tcp client disconnected", client=client, reason=reason)
        if client in self._sim_clients:
            self._sim_clients.discard(client)
            if not self._sim_clients:
                self.clock.release_simulator()
                log.info("simulator gone: back on the wall clock", time=self.clock.now())

    def _on_tcp_message(self, conn: StreamConnection, received: Received) -> None:
        client = self._clients.get(conn)
        if client is None:
            return
        message = received.message
        if isinstance(message, SimTimeSync_pb2.SimTimeSync):
            reason = self.clock.implausible(message.sim_time.sec, message.sim_time.nsec)
            if reason is not None:
                self.warnings.warn(
                    format_address(conn.peer), "dropped implausible SimTimeSync", reason=reason
                )
                return
            self._sim_clients.add(client)
            if self.real:
                self.inbox.add(message, TcpClient(client))
                return
            # Every datagram that arrived before this sync belongs before its tick (a robot's
            # prepare sent before it acknowledged the step the simulator now announces).
            for peer in self.peers.values():
                peer.drain()
            first = self._last_tick == float("-inf")
            # exact: the engine's clock must be the simulator's to the bit
            moved = self.clock.follow_simulator(exact_seconds(message.sim_time))
            self._feed(message, TcpClient(client))
            if moved or first:
                self._tick(self.clock.now())
            # Emulator extension: echo the sync once its tick is done, so that a lockstep
            # simulator can wait for what the refbox sent up to that time (a real refbox does
            # not answer; the simulator then runs without this barrier).
            if conn.is_open and self.engine.config.sim_link_extensions:
                conn.send(message)
            return
        self._feed(message, TcpClient(client))

    def _on_protocol_error(self, error: ProtocolError, source: Address) -> None:
        self.warnings.warn(
            format_address(source), "dropped frame", error=str(error), kind=type(error).__name__
        )

    # -- output ------------------------------------------------------------------------------
    def _carry_out(self, effects: list[Effect]) -> None:
        for effect in effects:
            if isinstance(effect, Outgoing):
                self._send(effect)
            elif isinstance(effect, RekeyTeamChannel):
                channel = Channel.of(effect.team)
                crypto = (
                    CryptoSettings(effect.key, Cipher.from_name(effect.cipher))
                    if effect.key
                    else CryptoSettings()
                )
                self.peers[channel].set_crypto(crypto)
                log.info("team channel crypto", channel=channel.value, encrypted=crypto.enabled)
            elif isinstance(effect, LogEntry) and effect.level == "warning":
                self.engine_warnings.warn(effect.event, effect.event, **effect.fields)
            elif isinstance(effect, LogEntry):
                log.log(_LEVELS.get(effect.level, 20), effect.event, **effect.fields)

    def _send(self, out: Outgoing) -> None:
        dest = out.destination
        try:
            if isinstance(dest, Channel):
                self.peers[dest].send(out.message)
            elif isinstance(dest, AllTcp):
                self.server.broadcast(out.message)
            else:
                conn = self._by_id.get(dest.client)
                if conn is not None and conn.is_open:
                    conn.send(out.message)
        except UsageError as error:  # e.g. a datagram over 1024 bytes: a bug worth seeing
            log.error("cannot send", type=out.message.DESCRIPTOR.full_name, error=str(error))

    # -- report ------------------------------------------------------------------------------
    def report(self) -> dict[str, Any]:
        """The game report, and (emulator extension) how late this process's loop ran."""
        data = self.engine.game_report().to_dict()
        data["loop_lag"] = {
            "worst": round(self.loop_lag.worst, 4),
            "period": self.loop_lag.period,
            "bound": round(self.loop_lag.bound, 4),
        }
        data["behaviour"] = self.engine.config.behaviour.value
        data["refired"] = self.inbox.refired  # real-2016-1: messages handled again in a cycle
        return data

    def write_report(self) -> Path | None:
        path = self.settings.report_path
        if path is None:
            return None
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps(self.report(), indent=2))
        tmp.replace(path)
        return path


_LEVELS = {"debug": 10, "info": 20, "warning": 30, "error": 40}


def _without_peer(fields: dict[str, Any]) -> dict[str, Any]:
    """An engine warning's fields (the rate limiter adds the kind as ``peer``)."""
    return {k: v for k, v in fields.items() if k != "peer"}


def _ports(peer: PeerSettings) -> str:
    return f"{peer.host} send {peer.send_port} recv {peer.recv_port}"
