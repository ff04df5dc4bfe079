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

from match_runner.tcp_record import TcpRecord
from wireformat.msgs.llsf_msgs import (
    GameInfo_pb2,
    GameState_pb2,
    MachineInfo_pb2,
    OrderInfo_pb2,
    RobotInfo_pb2,
    Team_pb2,
)
from wireformat.transport import Backoff, NotConnected, Received, StreamClient

GS = GameState_pb2.GameState
COLORS = {"cyan": Team_pb2.CYAN, "magenta": Team_pb2.MAGENTA}
PHASE_NUMBERS = {"exploration": GS.EXPLORATION, "production": GS.PRODUCTION}
#: reconnection attempts to a referee box that went away: at most a second apart
BACKOFF = Backoff(initial=0.1, maximum=1.0)


@dataclass
class RefereeView:
    """What the referee box last told its TCP clients."""

    phase: str = "PRE_GAME"
    state: str = "INIT"
    game_time: float = 0.0
    names: dict[str, str] = field(default_factory=lambda: {"cyan": "", "magenta": ""})
    points: dict[str, int] = field(default_factory=lambda: {"cyan": 0, "magenta": 0})
    #: machine name -> (team colour, zone state, type state), states NO_REPORT/CORRECT/WRONG
    reports: dict[str, tuple[str, int, int]] = field(default_factory=dict)
    #: (colour, number) -> robot state as the referee box sees it (ACTIVE, MAINTENANCE, ...)
    robots: dict[tuple[str, int], str] = field(default_factory=dict)
    orders: int = 0
    delivered: dict[str, int] = field(default_factory=lambda: {"cyan": 0, "magenta": 0})
    game_states: int = 0

    def machines_reported(self, color: str) -> int:
        """Own machines of ``color`` with a zone or a type reported."""
        return sum(
            1 for team, zone, kind in self.reports.values() if team == color and (zone or kind)
        )

    def update(self, message: object) -> None:
        """Take in one message from the referee box's TCP port."""
        if isinstance(message, GameState_pb2.GameState):
            self.game_states += 1
            self.phase = GS.Phase.Name(message.phase)
            self.state = GS.State.Name(message.state)
            self.game_time = message.game_time.sec + message.game_time.nsec * 1e-9
            self.names = {"cyan": message.team_cyan, "magenta": message.team_magenta}
            self.points = {"cyan": message.points_cyan, "magenta": message.points_magenta}
            if message.phase == GS.PRE_GAME:
                self.reports.clear()  # a new game (a restarted referee box): no verdicts yet
        elif isinstance(message, MachineInfo_pb2.MachineInfo):
            # The verdicts as they stand at the end of EXPLORATION: a real 2016-1 refbox sends
            # them only during that phase (in PRODUCTION the fields are unset, i.e. NO_REPORT),
            # and a verdict once given is never taken back.
            if self.phase not in ("PRE_GAME", "SETUP", "EXPLORATION"):
                return
            for m in message.machines:
                color = "cyan" if m.team_color == Team_pb2.CYAN else "magenta"
                old = self.reports.get(m.name, (color, 0, 0))
                self.reports[m.name] = (
                    color,
                    m.exploration_zone_state or old[1],
                    m.exploration_type_state or old[2],
                )
        elif isinstance(message, RobotInfo_pb2.RobotInfo):
            for r in message.robots:
                color = "cyan" if r.team_color == Team_pb2.CYAN else "magenta"
                self.robots[(color, r.number)] = RobotInfo_pb2.RobotState.Name(r.state)
        elif isinstance(message, OrderInfo_pb2.OrderInfo):
            self.orders = len(message.orders)
            self.delivered = {
                "cyan": sum(o.quantity_delivered_cyan for o in message.orders),
                "magenta": sum(o.quantity_delivered_magenta for o in message.orders),
            }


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
