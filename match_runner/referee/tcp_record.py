"""What the runner saw of a game on the referee box's TCP port, kept for the summary when there
is no game report (a real 2016-1 referee box writes none): the points each team had when each
phase ended (GameState), when the referee box's verdicts on all of a team's machines were in
(full-detail MachineInfo), and every order and delivery (OrderInfo). No I/O: ``take`` is fed
each message after ``RefereeView.update``.

Decisions where the spec is silent:

* A phase's points are the team's total at the phase's end less the total at the end of the
  phase before. The referee box recomputes the total at the start of a tick, so a GameState
  lags an award by a tick: the totals of GameStates in the first ``PHASE_LAG`` game seconds
  of the next phase (and in POST_GAME) still count for the phase that ended. Nothing scores in
  the first seconds of production (a robot holds no workpiece at its start).
* A delivery is a rise of an order's delivered count in OrderInfo, stamped with the game time
  of the last GameState; its points and judgement are not on the wire (only the total).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from match_runner.referee.view import RefereeView
from wireformat.msgs.llsf_msgs import (
    GameState_pb2,
    MachineInfo_pb2,
    OrderInfo_pb2,
    ProductColor_pb2,
)

PHASE_LAG = 5.0  # game seconds of the next phase whose GameStates still count for the last one
MACHINES_PER_TEAM = 6
COLORS = ("cyan", "magenta")
PLAYED = ("SETUP", "EXPLORATION", "PRODUCTION")


def _name(enum: Any, value: int) -> str:
    """``RING_BLUE`` -> ``BLUE``."""
    try:
        return str(enum.Name(value)).split("_", 1)[-1]
    except ValueError:
        return str(value)


def order_spec(order: OrderInfo_pb2.Order) -> dict[str, Any]:
    """An order's product and window, in the shape of ``orders.order_specs``."""
    return {
        "complexity": OrderInfo_pb2.Order.Complexity.Name(order.complexity),
        "base": _name(ProductColor_pb2.BaseColor, order.base_color),
        "rings": [_name(ProductColor_pb2.RingColor, r) for r in order.ring_colors],
        "cap": _name(ProductColor_pb2.CapColor, order.cap_color),
        "window": [order.delivery_period_begin, order.delivery_period_end],
        "gate": order.delivery_gate,
        "requested": order.quantity_requested,
    }


@dataclass
class TcpRecord:
    """The history of one game as the referee box's TCP clients see it."""

    #: phase -> colour -> the team's total when that phase ended (so far)
    phase_end_points: dict[str, dict[str, int]] = field(default_factory=dict)
    phases: list[str] = field(default_factory=list)  # phases seen, in order
    #: colour -> exploration game time at which all its machines' verdicts were seen
    all_reported_at: dict[str, float] = field(default_factory=dict)
    last_exploration_time: float = 0.0
    max_production_time: float = 0.0
    orders: dict[int, dict[str, Any]] = field(default_factory=dict)  # id -> spec
    first_seen: dict[int, float] = field(default_factory=dict)  # id -> production game time
    delivered: dict[tuple[int, str], int] = field(default_factory=dict)  # (id, colour) -> count
    #: one entry per delivery: order, team colour, game time, phase
    deliveries: list[dict[str, Any]] = field(default_factory=list)
    game_states: int = 0
    machine_infos: int = 0
    order_infos: int = 0

    def take(self, message: object, view: RefereeView) -> None:
        """Take in one message; ``view`` has been updated with it already."""
        if isinstance(message, GameState_pb2.GameState):
            self._game_state(view)
        elif isinstance(message, MachineInfo_pb2.MachineInfo):
            self.machine_infos += 1
            self._verdicts(view)
        elif isinstance(message, OrderInfo_pb2.OrderInfo):
            self.order_infos += 1
            self._orders(message, view)

    def _game_state(self, view: RefereeView) -> None:
        self.game_states += 1
        phase = view.phase
        if not self.phases or self.phases[-1] != phase:
            self.phases.append(phase)
        if phase == "EXPLORATION":
            self.last_exploration_time = view.game_time
        elif phase == "PRODUCTION":
            self.max_production_time = max(self.max_production_time, view.game_time)
        if phase in PLAYED:
            self.phase_end_points[phase] = dict(view.points)
        ended = self._phase_before(phase)
        if ended is not None and (phase == "POST_GAME" or view.game_time < PHASE_LAG):
            self.phase_end_points[ended] = dict(view.points)

    def _phase_before(self, phase: str) -> str | None:
        """The last played phase seen before ``phase``."""
        earlier = self.phases[: self.phases.index(phase)] if phase in self.phases else []
        played = [p for p in earlier if p in PLAYED]
        return played[-1] if played else None

    def _verdicts(self, view: RefereeView) -> None:
        for color in COLORS:
            if color in self.all_reported_at:
                continue
            own = [(zone, kind) for team, zone, kind in view.reports.values() if team == color]
            if len(own) == MACHINES_PER_TEAM and all(zone and kind for zone, kind in own):
                at = view.game_time if view.phase == "EXPLORATION" else self.last_exploration_time
                if "EXPLORATION" in self.phases:
                    self.all_reported_at[color] = at

    def _orders(self, message: OrderInfo_pb2.OrderInfo, view: RefereeView) -> None:
        for order in message.orders:
            self.orders.setdefault(order.id, order_spec(order))
            self.first_seen.setdefault(order.id, view.game_time)
            counts = {"cyan": order.quantity_delivered_cyan}
            counts["magenta"] = order.quantity_delivered_magenta
            for color, count in counts.items():
                before = self.delivered.get((order.id, color), 0)
                for _ in range(before, count):
                    self.deliveries.append(
                        {"order": order.id, "team": color, "game_time": view.game_time,
                         "phase": view.phase}
                    )  # fmt: skip
                self.delivered[(order.id, color)] = max(before, count)

    def points_by_phase(self, color: str) -> dict[str, int]:
        """The points of ``color`` in exploration and production, as far as they were played:
        the total at the phase's end less the total at the end of the phase before."""
        out: dict[str, int] = {}
        before = 0
        for phase in PLAYED:
            if phase not in self.phase_end_points:
                continue
            total = self.phase_end_points[phase].get(color, 0)
            if phase != "SETUP":  # nothing scores in setup
                out[phase.lower()] = total - before
            before = total
        return out

    def products_delivered(self, color: str) -> int:
        return sum(n for (_, c), n in self.delivered.items() if c == color)
