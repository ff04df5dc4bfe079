"""The summary of a match against a referee box that writes no game report (a real 2016-1
refbox): the same shape as ``summary.build_summary``, built from what the runner saw on
the referee box's TCP port (``TcpRecord``) and from the teamservers' stores, with
``"source": "referee box TCP"`` and the fields the wire does not carry listed under
``not_available`` (and null where they would be)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from match_runner.match.criteria import ExplorationCriteria
from match_runner.match.orders import order_specs, steps_done
from match_runner.match.settings import MatchSettings
from match_runner.referee.tcp_record import TcpRecord
from match_runner.referee.view import RefereeView

SOURCE = "referee box TCP"
NOT_AVAILABLE = [
    "orders[].teams[].deliveries[].points: a delivery's points (the total is in GameState)",
    "orders[].teams[].deliveries[].product and outcome: the referee box's judgement",
    "orders[].teams[].points",
    "game.overtime as the referee box decided it (inferred from production game time > 900 s)",
]
NO_VERDICTS = (
    "teams.*.exploration Zr ... acc_L, all_reported_at: exploration scored, but this referee "
    "box's MachineInfo carried no exploration verdicts (the zeros there are not counts)"
)
PRODUCTION_TIME = 900.0  # the rules' production phase before any overtime


def _criteria(view: RefereeView, record: TcpRecord, color: str) -> dict[str, Any]:
    """Z_r ... acc_L from the final verdicts of full-detail MachineInfo (CORRECT_REPORT 1,
    WRONG_REPORT 2 per own machine's zone and type)."""
    own = [(zone, kind) for team, zone, kind in view.reports.values() if team == color]
    criteria = ExplorationCriteria(
        zr=sum(1 for zone, _ in own if zone == 1),
        zw=sum(1 for zone, _ in own if zone == 2),
        lr=sum(1 for _, kind in own if kind == 1),
        lw=sum(1 for _, kind in own if kind == 2),
        refbox_points=record.points_by_phase(color).get("exploration", 0),
        all_reported_at=record.all_reported_at.get(color),
    )
    return criteria.to_dict()


def _orders(record: TcpRecord, stores: dict[str, Path]) -> list[dict[str, Any]]:
    specs = dict(record.orders)
    for path in stores.values():
        for order_id, spec in order_specs(path).items():
            specs.setdefault(order_id, spec)
    steps = {color: steps_done(path) for color, path in stores.items()}
    orders: dict[int, dict[str, Any]] = {
        order_id: {
            "order": order_id,
            "product": spec,
            "activated_at": record.first_seen.get(order_id),
            "teams": {},
        }
        for order_id, spec in specs.items()
    }

    def team(order_id: int, color: str) -> dict[str, Any]:
        entry = orders.setdefault(
            order_id, {"order": order_id, "product": None, "activated_at": None, "teams": {}}
        )
        teams: dict[str, Any] = entry["teams"]
        return teams.setdefault(  # type: ignore[no-any-return]
            color, {"steps_done": [], "steps_failed": [], "deliveries": [], "points": None}
        )

    for d in record.deliveries:
        team(d["order"], d["team"])["deliveries"].append(
            {"game_time": d["game_time"], "product": None, "outcome": "delivered", "points": None}
        )
    for color, by_order in steps.items():
        for order_id, done in by_order.items():
            t = team(order_id, color)
            t["steps_done"], t["steps_failed"] = done["done"], done["failed"]
    return [orders[k] for k in sorted(orders)]


def observed_summary(
    settings: MatchSettings,
    view: RefereeView,
    record: TcpRecord,
    stores: dict[str, Path],
    outcome: dict[str, Any],
) -> dict[str, Any]:
    """The summary from the TCP record, the stores and the run's ``outcome``."""
    teams: dict[str, Any] = {}
    for t in settings.teams:
        by_phase = record.points_by_phase(t.color)
        teams[t.color] = {
            "name": t.name,
            "robots": t.robots,
            "scheduler": t.scheduler,
            "k": t.k,
            "o_min": t.o_min,
            "points": view.points[t.color] if record.game_states else 0,
            "points_by_phase": by_phase,
            "exploration": _criteria(view, record, t.color),
            "products_delivered": record.products_delivered(t.color),
        }
    missing = list(NOT_AVAILABLE)
    scored = any(t["points_by_phase"].get("exploration", 0) for t in teams.values())
    if scored and not any(zone or kind for _, zone, kind in view.reports.values()):
        missing.append(NO_VERDICTS)
    return {
        **outcome,
        "source": SOURCE,
        "not_available": missing,
        "run_dir": str(settings.run_dir),
        "clock": settings.clock(),
        "seed": settings.seed,
        "fixture": str(settings.fixture) if settings.fixture else None,
        "phases": list(settings.phases),
        "refbox": settings.refbox_address(),
        "game": {
            "phase": view.phase,
            "game_time": round(view.game_time, 3),
            "overtime": record.max_production_time > PRODUCTION_TIME,
        },
        "teams": teams,
        "orders": _orders(record, stores),
    }
