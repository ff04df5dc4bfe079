"""The runner's seat at the referee box's TCP port: it names the teams, starts the game and
switches phases as a referee does, and reads what a referee tool may read (GameState,
full-detail MachineInfo with the report verdicts, RobotInfo, OrderInfo). Nothing read here
reaches a team: the teams hear the referee box only on their UDP channels.

A referee box that goes away (its process restarted, the link cut) is reconnected to by itself
(at most ``BACKOFF.maximum`` seconds between attempts). Once it answers again, its first
GameState is compared with what the referee asked for (``Wanted``) and what it lacks is asked
again, as a referee at a restarted referee box does: the team names, then the game state and
the phase (``restore``). A restarted referee box remembers nothing else: its points, reports
and game time start anew."""

from __future__ import annotations

import asyncio
import contextlib
import time
from dataclasses import dataclass, field

from match_runner.referee.tcp_record import TcpRecord
from match_runner.referee.view import RefereeView
from wireformat.msgs.llsf_msgs import (
    GameInfo_pb2,
    GameState_pb2,
    Team_pb2,
)
from wireformat.transport import Backoff, NotConnected, Received, StreamClient

GS = GameState_pb2.GameState
COLORS = {"cyan": Team_pb2.CYAN, "magenta": Team_pb2.MAGENTA}
PHASE_NUMBERS = {"exploration": GS.EXPLORATION, "production": GS.PRODUCTION}
#: reconnection attempts to a referee box that went away: at most a second apart
BACKOFF = Backoff(initial=0.1, maximum=1.0)


@dataclass
class Wanted:
    """What the referee asked of the referee box: the team names, RUNNING, the phase."""

    names: dict[str, str] = field(default_factory=dict)
    running: bool = False
    phase: str | None = None  # exploration, production, post_game


def restore(wanted: Wanted, state: GameState_pb2.GameState) -> list[object]:
    """What to ask again of a referee box whose GameState is ``state`` (its first after a
    reconnect): the names it lacks, then RUNNING and the phase if it is not in them."""
    names = {"cyan": state.team_cyan, "magenta": state.team_magenta}
    messages: list[object] = [
        GameInfo_pb2.SetTeamName(team_name=name, team_color=COLORS[color])
        for color, name in sorted(wanted.names.items())
        if names[color] != name
    ]
    if wanted.phase is None:
        return messages
    phase = PHASE_NUMBERS.get(wanted.phase, GS.POST_GAME)
    if wanted.running and state.state != GS.RUNNING and state.phase != GS.POST_GAME:
        messages.append(GameState_pb2.SetGameState(state=GS.RUNNING))
    if state.phase != phase:
        messages.append(GameState_pb2.SetGamePhase(phase=phase))
    return messages


class Referee:
    """A TCP client of the referee box that plays the referee."""

    def __init__(self, host: str, port: int) -> None:
        self.view = RefereeView()
        self.record = TcpRecord()
        self.address = f"{host}:{port}"
        self.wanted = Wanted()
        #: wall times (``time.time()``) the link came up, and of each restore after a reconnect
        self.connects: list[float] = []
        self.restores: list[tuple[float, list[str]]] = []
        self._restoring = False
        self._client = StreamClient(
            host, port, on_message=self._on_message, on_connect=self._on_connect, backoff=BACKOFF
        )

    async def start(self, timeout: float) -> None:
        """Connect (raises ``TimeoutError`` if the referee box does not answer in time)."""
        await self._client.start()
        try:
            await self._client.wait_connected(timeout)
        except TimeoutError:
            raise TimeoutError(f"no referee box answers at {self.address}") from None

    async def first_game_state(self, timeout: float) -> None:
        """Until the referee box's first GameState (it sends one a second); raises
        ``TimeoutError`` naming the address."""
        deadline = time.monotonic() + timeout
        while self.view.game_states == 0:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no GameState from the referee box at {self.address}")
            await asyncio.sleep(0.05)

    async def close(self) -> None:
        await self._client.close()

    @property
    def connected(self) -> bool:
        return self._client.connected

    def _on_connect(self) -> None:
        self.connects.append(time.time())
        if len(self.connects) > 1:  # a reconnect: a restarted referee box knows nothing
            self._restoring = True
            self.view.robots.clear()

    def _on_message(self, received: Received) -> None:
        message = received.message
        if self._restoring and isinstance(message, GameState_pb2.GameState):
            self._restoring = False
            again = restore(self.wanted, message)
            for m in again:
                self._send(m)
            self.restores.append((time.time(), [type(m).__name__ for m in again]))
        self.view.update(message)
        self.record.take(message, self.view)

    def _send(self, message: object) -> None:
        """Send if connected; without a link the request waits in ``wanted`` for the
        reconnect's restore."""
        with contextlib.suppress(NotConnected):
            self._client.send(message)  # type: ignore[arg-type]

    def name_team(self, color: str, name: str) -> None:
        """SetTeamName: the referee box then names the team in GameState."""
        self.wanted.names[color] = name
        self._send(GameInfo_pb2.SetTeamName(team_name=name, team_color=COLORS[color]))

    def start_game(self) -> None:
        """SetGameState RUNNING."""
        self.wanted.running = True
        self._send(GameState_pb2.SetGameState(state=GS.RUNNING))

    def set_phase(self, phase: str) -> None:
        """SetGamePhase: ``exploration``, ``production`` or ``post_game``."""
        self.wanted.phase = phase
        number = PHASE_NUMBERS.get(phase, GS.POST_GAME)
        self._send(GameState_pb2.SetGamePhase(phase=number))
