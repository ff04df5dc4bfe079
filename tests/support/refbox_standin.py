"""A stand-in for a real 2016 referee box's time handling, on a loopback TCP port.

The core, :class:`RealRefboxTime`, is the CLIPS rules of refbox tag 2016-1 with
``/llsfrb/simulation/time-sync/enable: true`` and ``estimate-time: false``:

* ``sim-net-recv-SimTimeSync``: the refbox's time *is* the last SimTimeSync's ``sim_time``
  (microsecond resolution), backwards too; there is no answer to the simulator.
* ``game-update-gametime-points`` on every 40 ms timer tick: while RUNNING in SETUP,
  EXPLORATION or PRODUCTION the game time grows by (time - last time), which is negative after a
  backward step; ``game-update-last-time`` otherwise only moves the last time along.
* ``net-send-GameState`` every 1 s of *wall* time, to every TCP client.

Without time sync (``sync_enabled=False``) the refbox's time is the wall clock. The shell,
:class:`RefboxStandIn`, counts every SimTimeSync with its arrival time, and keeps the game times
of all ticks, so that a test can see a backward step and the message rate.
"""

from __future__ import annotations

import asyncio
import contextlib
from dataclasses import dataclass, field

from google.protobuf.message import Message

from wireformat.msgs.llsf_msgs import GameState_pb2, SimTimeSync_pb2
from wireformat.transport import Received, StreamConnection, StreamServer

GS = GameState_pb2.GameState
TIMED = (GS.SETUP, GS.EXPLORATION, GS.PRODUCTION)


def game_state(phase: int, state: int, game_time: float) -> GameState_pb2.GameState:
    """A GameState as the refbox sends it (game time at microsecond resolution)."""
    msg = GS(phase=phase, state=state)  # type: ignore[arg-type]
    ns = round(game_time * 1e6) * 1000
    msg.game_time.sec, msg.game_time.nsec = ns // 1_000_000_000, ns % 1_000_000_000
    return msg


@dataclass
class RealRefboxTime:
    """The 2016 refbox's clock and game time; ``tick(wall)`` is its 40 ms timer."""

    phase: int = GS.PRE_GAME
    state: int = GS.WAIT_START
    game_time: float = 0.0
    now: float = 0.0  # the refbox's time: the last sync's, or the wall clock without sync
    sync_enabled: bool = True
    last_time: float = field(init=False)
    went_back: bool = False  # the game time ever decreased while the game ran
    game_times: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.last_time = self.now

    def on_sync(self, msg: SimTimeSync_pb2.SimTimeSync) -> None:
        if self.sync_enabled:
            self.now = msg.sim_time.sec + (msg.sim_time.nsec // 1000) / 1e6

    def tick(self, wall: float) -> None:
        if not self.sync_enabled:
            self.now = wall
        if self.state == GS.RUNNING and self.phase in TIMED:
            step = self.now - self.last_time
            self.went_back |= step < 0
            self.game_time += step
            self.game_times.append(self.game_time)
        self.last_time = self.now

    def game_state(self) -> GameState_pb2.GameState:
        return game_state(self.phase, self.state, self.game_time)


class RefboxStandIn:
    """``async with RefboxStandIn(core) as refbox``: a TCP port that handles time as above."""

    def __init__(
        self, core: RealRefboxTime, tick_period: float = 0.04, game_state_period: float = 1.0
    ) -> None:
        self.core = core
        self.tick_period = tick_period
        self.game_state_period = game_state_period
        self.server = StreamServer(0, "127.0.0.1", on_message=self._on_message)
        self.syncs: list[tuple[float, SimTimeSync_pb2.SimTimeSync]] = []  # (arrival, message)
        self.others: list[Message] = []
        self._task: asyncio.Task[None] | None = None

    @property
    def port(self) -> int:
        return self.server.port

    @property
    def sync_times(self) -> list[float]:
        return [m.sim_time.sec + m.sim_time.nsec / 1e9 for _, m in self.syncs]

    def _on_message(self, conn: StreamConnection, received: Received) -> None:
        msg = received.message
        if isinstance(msg, SimTimeSync_pb2.SimTimeSync):
            self.syncs.append((asyncio.get_running_loop().time(), msg))
            self.core.on_sync(msg)
        else:
            self.others.append(msg)

    async def _timer(self) -> None:
        loop = asyncio.get_running_loop()
        next_state = loop.time()
        while True:
            self.core.tick(loop.time())
            if loop.time() >= next_state:
                next_state += self.game_state_period
                self.server.broadcast(self.core.game_state())
            await asyncio.sleep(self.tick_period)

    def drop_clients(self) -> None:
        """Close every client connection (a network blip); the port stays open."""
        for conn in list(self.server.connections):
            conn.close()

    async def __aenter__(self) -> RefboxStandIn:
        await self.server.start()
        self._task = asyncio.get_running_loop().create_task(self._timer())
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        await self.server.close()
