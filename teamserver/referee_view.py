"""What the referee box has told the team, kept up to date from its messages (no I/O).

Only team-visible messages: the public GameState, ExplorationInfo and OrderInfo, and on the team
channel MachineReportInfo, the team's MachineInfo and RingInfo. Nothing here comes from the
referee box's TCP port or from a simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from field_model import MACHINE_NAMES, MachineState, Team, machine_team
from teamserver.lights import LampPattern, pattern_of_lights
from teamserver.machines import parse_state
from wireformat.msgs.llsf_msgs import (
    ExplorationInfo_pb2,
    GameState_pb2,
    MachineInfo_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RingInfo_pb2,
    RobotInfo_pb2,
)
from wireformat.timestamps import seconds

Phase = GameState_pb2.GameState.Phase
State = GameState_pb2.GameState.State


@dataclass(frozen=True, slots=True)
class Order:
    """One order of OrderInfo, with what our team delivered of it."""

    id: int
    complexity: int
    base: int
    rings: tuple[int, ...]
    cap: int
    requested: int
    delivered: int
    start: float
    end: float
    gate: int

    @property
    def remaining(self) -> int:
        return max(0, self.requested - self.delivered)


@dataclass
class MachineView:
    name: str
    type: str = ""
    state: MachineState | None = None
    zone: int | None = None
    rings: tuple[int, ...] = ()
    seen_at: float = 0.0  # game time of the MachineInfo that told us


@dataclass
class RefereeView:
    """The referee box's latest word, per topic."""

    team: Team
    team_name: str
    phase: int = Phase.PRE_GAME
    state: int = State.INIT
    game_time: float = 0.0
    points: dict[Team, int] = field(default_factory=lambda: {Team.CYAN: 0, Team.MAGENTA: 0})
    names: dict[Team, str] = field(default_factory=lambda: {Team.CYAN: "", Team.MAGENTA: ""})
    exploration_zones: dict[Team, list[int]] = field(default_factory=dict)
    signals: dict[str, LampPattern] = field(default_factory=dict)
    reported: set[str] = field(default_factory=set)  # MachineReportInfo of our team
    machines: dict[str, MachineView] = field(default_factory=dict)
    ring_costs: dict[int, int] = field(default_factory=dict)
    orders: dict[int, Order] = field(default_factory=dict)
    robots: dict[int, float] = field(default_factory=dict)  # RobotInfo: our number -> last seen

    def on_robot_info(self, msg: RobotInfo_pb2.RobotInfo) -> None:
        """Which of our robots the referee box sees (the 2016-1 RobotInfo has no maintenance
        state, so this is for the record and the log only)."""
        self.robots = {
            r.number: seconds(r.last_seen) for r in msg.robots if Team(r.team_color) is self.team
        }

    @property
    def named(self) -> bool:
        """The public GameState names our team (its channel is encrypted from then on)."""
        return bool(self.team_name) and self.names[self.team] == self.team_name

    @property
    def running(self) -> bool:
        return self.state == State.RUNNING

    def on_game_state(self, msg: GameState_pb2.GameState) -> None:
        self.phase, self.state = msg.phase, msg.state
        self.game_time = seconds(msg.game_time)
        self.points = {Team.CYAN: msg.points_cyan, Team.MAGENTA: msg.points_magenta}
        self.names = {Team.CYAN: msg.team_cyan, Team.MAGENTA: msg.team_magenta}

    def on_exploration_info(self, msg: ExplorationInfo_pb2.ExplorationInfo) -> None:
        zones: dict[Team, list[int]] = {Team.CYAN: [], Team.MAGENTA: []}
        for z in msg.zones:
            zones[Team(z.team_color)].append(z.zone)
        self.exploration_zones = zones
        self.signals = {
            s.type: pattern_of_lights((light.color, light.state) for light in s.lights)
            for s in msg.signals
        }

    def on_machine_report_info(self, msg: MachineReport_pb2.MachineReportInfo) -> None:
        if Team(msg.team_color) is self.team:
            self.reported = set(msg.reported_machines)

    def on_machine_info(self, msg: MachineInfo_pb2.MachineInfo, now: float) -> list[MachineView]:
        """Team MachineInfo (``now``: the teamserver's clock); returns the machines that
        changed."""
        changed: list[MachineView] = []
        for m in msg.machines:
            if m.name not in MACHINE_NAMES or machine_team(m.name) is not self.team:
                continue  # not one of ours (team MachineInfo lists only the team's machines)
            view = self.machines.setdefault(m.name, MachineView(m.name))
            state = parse_state(m.state) if m.HasField("state") else view.state
            zone = m.zone if m.HasField("zone") else view.zone
            if state is not view.state or zone != view.zone:
                changed.append(view)
            view.state = state
            view.type = m.type or view.type
            view.zone = zone
            view.rings = tuple(m.ring_colors) or view.rings
            view.seen_at = now
        return changed

    def on_ring_info(self, msg: RingInfo_pb2.RingInfo) -> None:
        self.ring_costs = {r.ring_color: r.raw_material for r in msg.rings}

    def on_order_info(self, msg: OrderInfo_pb2.OrderInfo) -> None:
        for o in msg.orders:
            delivered = (
                o.quantity_delivered_cyan
                if self.team is Team.CYAN
                else o.quantity_delivered_magenta
            )
            self.orders[o.id] = Order(
                id=o.id,
                complexity=o.complexity,
                base=o.base_color,
                rings=tuple(o.ring_colors),
                cap=o.cap_color,
                requested=o.quantity_requested,
                delivered=delivered,
                start=float(o.delivery_period_begin),
                end=float(o.delivery_period_end),
                gate=o.delivery_gate,
            )
