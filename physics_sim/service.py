"""The simulator as an asyncio process: a thin shell around :class:`SimulationHub`.

It owns the sockets and the one timer: a TCP server for the robot links, a TCP client to the
referee box's port (MachineInfo and GameState in; SimTimeSync and machine events out), and a
loop that calls ``hub.poll(now)`` at the deadline the hub asks for, or at once when a message
arrives. When the hub refuses to send its clock to the referee box (``hub.refusal``, see
refbox_gate), ``refused`` is set and the loop stops; the process then exits saying why.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path

import structlog
from google.protobuf.message import Message

from physics_sim.hub import SimulationHub
from physics_sim.render import top_down_png
from wireformat.errors import ProtocolError, UsageError
from wireformat.msgs.llsf_msgs import GameState_pb2, MachineInfo_pb2, SimTimeSync_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2
from wireformat.timestamps import time_ns
from wireformat.transport import (
    Backoff,
    Received,
    StreamClient,
    StreamConnection,
    StreamLimits,
    StreamServer,
)
from wireformat.transport.common import Address, format_address
from wireformat.transport.throttle import RateLimitedWarnings

log = structlog.get_logger("physics_sim")
DEFAULT_LIMITS = StreamLimits()
#: reconnection to a referee box that went away (restarted, link cut): attempts at most 1 s
#: apart, so the link is back within about a second of the referee box listening again
REFBOX_BACKOFF = Backoff(initial=0.1, maximum=1.0)


@dataclass(frozen=True)
class SimServiceSettings:
    """Where the simulator listens for robots and where the referee box is."""

    robot_host: str = "::"
    robot_port: int = 4450
    refbox_host: str | None = "localhost"  # None: run without a referee box
    refbox_port: int = 4444
    picture_path: Path | None = None  # top-down PNG written at exit
    limits: StreamLimits = DEFAULT_LIMITS  # what one robot-link peer may hold


class SimService:
    """Runs one simulator: ``await start()``, then ``await close()``."""

    def __init__(self, hub: SimulationHub, settings: SimServiceSettings) -> None:
        self.hub = hub
        self.settings = settings
        # Bad input is logged per peer: the first lines in full, then a count every 5 s.
        self.warnings = RateLimitedWarnings(lambda event, fields: log.warning(event, **fields))
        self.server = StreamServer(
            settings.robot_port,
            settings.robot_host,
            on_message=self._on_robot_message,
            on_connect=self._on_robot_connect,
            on_disconnect=self._on_robot_disconnect,
            on_error=self._on_protocol_error,
            limits=settings.limits,
        )
        self.refbox: StreamClient | None = None
        if settings.refbox_host is not None:
            self.refbox = StreamClient(
                settings.refbox_host,
                settings.refbox_port,
                on_message=self._on_refbox_message,
                on_connect=self._on_refbox_connect,
                on_disconnect=self._on_refbox_lost,
                on_error=self._on_protocol_error,
                backoff=REFBOX_BACKOFF,
            )
        self._sessions: dict[StreamConnection, int] = {}
        self._connections: dict[int, StreamConnection] = {}
        self._wake = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        self._stopping = False
        self.refbox_dropped = 0  # messages for a referee box that was not connected
        self.refused = asyncio.Event()  # the hub refused the referee box (hub.refusal says why)

    async def start(self) -> None:
        await self.server.start()
        if self.refbox is not None:
            await self.refbox.start()
        self._task = asyncio.get_running_loop().create_task(self._run())
        log.info(
            "simulator started",
            robots=f"{self.settings.robot_host}:{self.server.port}",
            refbox=f"{self.settings.refbox_host}:{self.settings.refbox_port}",
            mode=self.hub.config.mode.value,
            speed=self.hub.config.speed,
        )

    async def close(self) -> None:
        self._stopping = True
        self._wake.set()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        log.info(
            "simulator stopped",
            sim_time=self.hub.world.time,
            syncs_sent=self.hub.syncs_sent,
            refire_guard=asdict(self.hub.refire_guard.stats),
        )
        if self.settings.picture_path is not None:
            self.write_picture(self.settings.picture_path)
        if self.refbox is not None:
            await self.refbox.close()
        await self.server.close()
        self.warnings.flush()

    def write_picture(self, path: Path) -> Path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(top_down_png(self.hub.world.snapshot()))
        return path

    # -- the one timer -----------------------------------------------------------------------
    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        while not self._stopping:
            try:
                deadline = self.hub.poll(loop.time())
                self._flush(loop.time())
                release = self.hub.refbox_release_at  # held by the re-fire guard
                if release is not None and (deadline is None or release < deadline):
                    deadline = release
            except Exception as exc:  # a bug must not stop the world for good
                self.warnings.warn(
                    "clock",
                    "simulation step failed",
                    error=f"{type(exc).__name__}: {exc}",
                    traceback=traceback.format_exc(limit=8),
                )
                await asyncio.sleep(0.01)
                continue
            for note in self.hub.gate.notes:
                log.info("referee box clock", decision=note, sim_time=self.hub.world.time)
            self.hub.gate.notes.clear()
            if self.hub.refusal is not None:
                log.error("not sending the clock to this referee box", reason=self.hub.refusal)
                self.refused.set()
                return
            self._wake.clear()
            if deadline is None:  # lockstep: only a message can move time on
                await self._wake.wait()
                continue
            delay = deadline - loop.time()
            if self.hub.blocked_on_refbox or self.hub.blocked_on_robots:
                delay = 0.005  # the referee box's or a robot's acknowledgement wakes us first
            elif delay <= 0 or math.isinf(self.hub.config.speed):
                await asyncio.sleep(0)  # flat out, but let the sockets in
                continue
            # asyncio.timeout, not wait_for: on 3.11 wait_for can swallow a cancellation that
            # arrives as the event is set, and the simulator then never stops.
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(delay):
                    await self._wake.wait()

    def _flush(self, now: float) -> None:
        # The referee box first: it must have the SimTimeSync of a step before any robot can
        # react to that step, or a robot's message could reach it still at the step before.
        to_refbox = self.hub.drain_refbox_messages(now)
        if self.refbox is not None and self.refbox.connected:
            try:
                self.refbox.send_all(to_refbox)
            except UsageError:  # the link went down between the check and the send
                self.refbox_dropped += len(to_refbox)
        else:
            self.refbox_dropped += len(to_refbox)
        # One write per link: its messages in order (links are independent streams).
        batches: dict[int, list[Message]] = {}
        for sid, message in self.hub.drain_robot_messages():
            if isinstance(message, SimRobotLink_pb2.SimRobotWelcome) and not message.accepted:
                conn = self._connections.get(sid)
                peer = format_address(conn.peer) if conn is not None else f"session {sid}"
                self.warnings.warn(peer, "robot hello refused", reason=message.reason)
            batches.setdefault(sid, []).append(message)
        for sid, messages in batches.items():
            conn = self._connections.get(sid)
            if conn is not None and conn.is_open:
                conn.send_all(messages)

    # -- robot links -------------------------------------------------------------------------
    def _on_robot_connect(self, conn: StreamConnection) -> None:
        sid = self.hub.connect()
        self._sessions[conn] = sid
        self._connections[sid] = conn
        log.info("robot link connected", session=sid, peer=format_address(conn.peer))

    def _on_robot_disconnect(self, conn: StreamConnection, reason: str) -> None:
        sid = self._sessions.pop(conn, None)
        if sid is not None:
            self._connections.pop(sid, None)
            self.hub.disconnect(sid)
            log.info("robot link closed", session=sid, reason=reason)
            self._wake.set()

    def _on_robot_message(self, conn: StreamConnection, received: Received) -> None:
        sid = self._sessions.get(conn)
        if sid is not None:
            errors = self.hub.stats.protocol_errors
            self.hub.receive(sid, received.message)
            if self.hub.stats.protocol_errors > errors:  # e.g. a non-finite drive command
                self.warnings.warn(
                    format_address(conn.peer),
                    "robot message refused",
                    type=received.message.DESCRIPTOR.full_name,
                    error=self.hub.stats.errors[-1],
                )
            self._wake.set()

    # -- referee box -------------------------------------------------------------------------
    def _on_refbox_connect(self) -> None:
        log.info("referee box connected")
        self.hub.refbox_connected(asyncio.get_running_loop().time())
        self._wake.set()

    def _on_refbox_message(self, received: Received) -> None:
        msg = received.message
        self.hub.refbox_heard(asyncio.get_running_loop().time())
        if isinstance(msg, GameState_pb2.GameState):
            self.hub.on_game_state(msg, asyncio.get_running_loop().time())
            self._wake.set()
        elif isinstance(msg, MachineInfo_pb2.MachineInfo):
            self.hub.on_machine_info(msg)
            self._wake.set()
        elif isinstance(msg, SimTimeSync_pb2.SimTimeSync):  # the emulator's acknowledgement
            self.hub.on_refbox_time(time_ns(msg.sim_time))
            self._wake.set()

    def _on_refbox_lost(self, reason: str) -> None:
        log.warning("referee box lost", reason=reason)
        self.hub.refbox_lost()
        self._wake.set()

    def _on_protocol_error(self, error: ProtocolError, source: Address) -> None:
        self.warnings.warn(
            format_address(source), "dropped frame", error=str(error), kind=type(error).__name__
        )
