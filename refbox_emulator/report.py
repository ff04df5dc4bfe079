"""The game report (issue point 9): every point event, the machine state history, the order
history and the final score, as a JSON-able dict and as a readable text summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from field_model import Team
from refbox_emulator.delivery import DeliveryOutcome, DeliveryVerdict
from refbox_emulator.game_state import Phase
from refbox_emulator.machines import StateChange
from refbox_emulator.scoring import PointEvent, Scoreboard


@dataclass(frozen=True, slots=True)
class OrderEvent:
    """An order activation, or the judgement of a delivery report."""

    game_time: float
    order_id: int | None
    what: str
    team: Team | None = None
    points: int = 0
    product: str = ""


@dataclass(slots=True)
class GameHistory:
    """What happened to machines and orders during the game (point events live in the
    scoreboard)."""

    machine_changes: list[StateChange] = field(default_factory=list)
    order_events: list[OrderEvent] = field(default_factory=list)

    def order_activated(self, order_id: int, game_time: float) -> None:
        """Record an order activation."""
        self.order_events.append(OrderEvent(game_time, order_id, "activated"))

    def delivery_judged(self, verdict: DeliveryVerdict, decided_at: float) -> None:
        """Record the judgement of a delivery report at production time ``decided_at``."""
        r = verdict.report
        what = verdict.outcome.value
        if verdict.outcome is not DeliveryOutcome.PENDING and decided_at != r.game_time:
            what += f" (pending since {r.game_time:.2f})"
        self.order_events.append(
            OrderEvent(
                game_time=decided_at,
                order_id=verdict.order_id,
                what=what,
                team=r.team,
                points=sum(a.points for a in verdict.awards),
                product=r.product.describe() if r.product else f"order {r.order_id}",
            )
        )


def _event_dict(e: PointEvent) -> dict[str, Any]:
    return {
        "team": e.team.name,
        "phase": e.phase.name,
        "game_time": round(e.game_time, 3),
        "points": e.points,
        "reason": e.reason,
    }


@dataclass(frozen=True, slots=True)
class GameReport:
    """A snapshot of the game for the record."""

    team_names: dict[Team, str]
    phase: Phase
    game_time: float
    overtime: bool
    scores: dict[Team, int]
    phase_totals: dict[Team, dict[Phase, int]]
    point_events: tuple[PointEvent, ...]
    history: GameHistory
    seed: int
    fixture_used: bool

    @staticmethod
    def of(
        scoreboard: Scoreboard,
        history: GameHistory,
        team_names: dict[Team, str],
        phase: Phase,
        game_time: float,
        overtime: bool,
        seed: int,
        fixture_used: bool,
    ) -> GameReport:
        """The report of a game from its scoreboard and history."""
        return GameReport(
            team_names=dict(team_names),
            phase=phase,
            game_time=game_time,
            overtime=overtime,
            scores={t: scoreboard.score(t) for t in Team},
            phase_totals={t: scoreboard.phase_totals(t) for t in Team},
            point_events=scoreboard.events,
            history=history,
            seed=seed,
            fixture_used=fixture_used,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (``json.dumps`` works on it directly)."""
        return {
            "teams": {t.name: self.team_names[t] for t in Team},
            "phase": self.phase.name,
            "game_time": round(self.game_time, 3),
            "overtime": self.overtime,
            "seed": self.seed,
            "fixture": self.fixture_used,
            "score": {t.name: self.scores[t] for t in Team},
            "phase_totals": {
                t.name: {p.name: v for p, v in self.phase_totals[t].items()} for t in Team
            },
            "point_events": [_event_dict(e) for e in self.point_events],
            "machine_history": [
                {
                    "machine": c.machine,
                    "game_time": round(c.game_time, 3),
                    "from": c.old.value,
                    "to": c.new.value,
                    "reason": c.reason,
                }
                for c in self.history.machine_changes
            ],
            "order_history": [
                {
                    "game_time": round(o.game_time, 3),
                    "order": o.order_id,
                    "event": o.what,
                    "team": o.team.name if o.team is not None else None,
                    "points": o.points,
                    "product": o.product,
                }
                for o in self.history.order_events
            ],
        }

    def summary(self) -> str:
        """A readable summary for the console."""
        lines = [
            f"Game report ({self.phase.name}, t={self.game_time:.1f} s"
            f"{', overtime' if self.overtime else ''})"
        ]
        for t in Team:
            totals = ", ".join(
                f"{p.name.lower()} {v}" for p, v in sorted(self.phase_totals[t].items())
            )
            name = self.team_names[t] or "-"
            lines.append(
                f"  {t.name:<8} {name:<20} {self.scores[t]:>4} points ({totals or 'none'})"
            )
        lines.append("Point events:")
        for e in self.point_events:
            when = f"{e.phase.name:<11} {e.game_time:8.2f}"
            lines.append(f"  {when}  {e.team.name:<7} {e.points:+4d}  {e.reason}")
        deliveries = [o for o in self.history.order_events if o.team is not None]
        lines.append(f"Deliveries: {len(deliveries)}")
        for o in deliveries:
            order = f"order {o.order_id}" if o.order_id is not None else "no order"
            assert o.team is not None
            outcome = f"{order}: {o.what} ({o.points:+d})"
            lines.append(f"  {o.game_time:8.2f}  {o.team.name:<7} {o.product:<28} {outcome}")
        lines.append(f"Machine state changes: {len(self.history.machine_changes)}")
        return "\n".join(lines)
