"""The runner's seat at the referee box's TCP port: it names the teams, starts the game and
switches phases as a referee does, and reads what a referee tool may read (GameState,
full-detail MachineInfo with the report verdicts, RobotInfo, OrderInfo). Nothing read here
reaches a team: the teams hear the referee box only on their UDP channels."""

from __future__ import annotations

import asyncio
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
from wireformat.transport import Received, StreamClient

GS = GameState_pb2.GameState
COLORS = {"cyan": Team_pb2.CYAN, "magenta": Team_pb2.MAGENTA}
PHASE_NUMBERS = {"exploration": GS.EXPLORATION, "production": GS.PRODUCTION}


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
        elif isinstance(message, MachineInfo_pb2.MachineInfo):
            for m in message.machines:
                color = "cyan" if m.team_color == Team_pb2.CYAN else "magenta"
                self.reports[m.name] = (
                    color,
                    m.exploration_zone_state,
                    m.exploration_type_state,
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


class Referee:
    """A TCP client of the referee box that plays the referee."""

    def __init__(self, host: str, port: int) -> None:
        self.view = RefereeView()
        self.record = TcpRecord()
        self.address = f"{host}:{port}"
        self._client = StreamClient(host, port, on_message=self._on_message)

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

    def _on_message(self, received: Received) -> None:
        self.view.update(received.message)
        self.record.take(received.message, self.view)

    def name_team(self, color: str, name: str) -> None:
        """SetTeamName: the referee box then names the team in GameState."""
        self._client.send(GameInfo_pb2.SetTeamName(team_name=name, team_color=COLORS[color]))

    def start_game(self) -> None:
        """SetGameState RUNNING."""
        self._client.send(GameState_pb2.SetGameState(state=GS.RUNNING))

    def set_phase(self, phase: str) -> None:
        """SetGamePhase: ``exploration``, ``production`` or ``post_game``."""
        number = PHASE_NUMBERS.get(phase, GS.POST_GAME)
        self._client.send(GameState_pb2.SetGamePhase(phase=number))
