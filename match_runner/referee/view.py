"""What the referee box last told its TCP clients (GameState, full-detail MachineInfo with the
report verdicts, RobotInfo, OrderInfo), as the runner's referee reads it. No I/O: ``update`` is
fed each message the referee's TCP client receives."""

from __future__ import annotations

from dataclasses import dataclass, field

from wireformat import timestamps
from wireformat.msgs.llsf_msgs import (
    GameState_pb2,
    MachineInfo_pb2,
    OrderInfo_pb2,
    RobotInfo_pb2,
    Team_pb2,
)

GS = GameState_pb2.GameState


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
            self.game_time = timestamps.seconds(message.game_time)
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
