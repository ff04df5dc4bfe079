"""Per order, what each team built and delivered: the order's product and window from a
teamserver's store (table ``product_orders``, filled from OrderInfo), the production steps done
from its tasks (a production task's decision key is ``p<product>-o<order>-<step>``), and the
referee box's judgement of each delivery from its game report. The stores are read with the
standard library's sqlite3, as files; nothing of the teamserver is imported."""

from __future__ import annotations

import contextlib
import re
import sqlite3
from pathlib import Path
from typing import Any

from wireformat.msgs.llsf_msgs import ProductColor_pb2

_STEP = re.compile(r"^p\d+-o(\d+)-(.+)$")
_COLORS = ("cyan", "magenta")


def _color(enum: Any, value: int | None) -> str | None:
    if value is None:
        return None
    try:
        return str(enum.Name(value)).split("_", 1)[1]
    except ValueError:
        return str(value)


def _query(store: Path, sql: str) -> list[sqlite3.Row]:
    if not store.exists():
        return []
    # read-write mode only so that closing the last connection removes the empty -wal/-shm
    # files a read-only one would leave beside the store; nothing is written
    with contextlib.closing(sqlite3.connect(store)) as db:
        db.row_factory = sqlite3.Row
        try:
            return list(db.execute(sql))
        except sqlite3.Error:
            return []


def order_specs(store: Path) -> dict[int, dict[str, Any]]:
    """Order id -> product and delivery window, as the team learnt them."""
    specs: dict[int, dict[str, Any]] = {}
    for row in _query(store, "SELECT * FROM product_orders ORDER BY id"):
        rings = [row[f"ring{i}"] for i in (1, 2, 3) if row[f"ring{i}"] is not None]
        specs[int(row["id"])] = {
            "complexity": f"C{row['complexity']}",
            "base": _color(ProductColor_pb2.BaseColor, row["base_color"]),
            "rings": [_color(ProductColor_pb2.RingColor, r) for r in rings],
            "cap": _color(ProductColor_pb2.CapColor, row["cap_color"]),
            "window": [row["delivery_period_begin"], row["delivery_period_end"]],
            "gate": row["delivery_gate"],
            "requested": row["quantity_requested"],
        }
    return specs


def steps_done(store: Path) -> dict[int, dict[str, list[str]]]:
    """Order id -> {"done": steps that succeeded, "failed": steps that failed}, in task order."""
    out: dict[int, dict[str, list[str]]] = {}
    rows = _query(
        store, "SELECT decision_key, success FROM tasks WHERE success IS NOT NULL ORDER BY task_id"
    )
    for row in rows:
        match = _STEP.match(str(row["decision_key"]))
        if match is None:
            continue
        entry = out.setdefault(int(match.group(1)), {"done": [], "failed": []})
        entry["done" if row["success"] else "failed"].append(match.group(2))
    return out


def order_outcomes(report: dict[str, Any], stores: dict[str, Path]) -> list[dict[str, Any]]:
    """One entry per order the referee box activated or a team worked on or delivered."""
    specs: dict[int, dict[str, Any]] = {}
    steps = {color: steps_done(path) for color, path in stores.items()}
    for path in stores.values():
        for order_id, spec in order_specs(path).items():
            specs.setdefault(order_id, spec)
    orders: dict[int, dict[str, Any]] = {}

    def entry(order_id: int) -> dict[str, Any]:
        return orders.setdefault(
            order_id,
            {
                "order": order_id,
                "product": specs.get(order_id),
                "activated_at": None,
                "teams": {},
            },
        )

    def team(order_id: int, color: str) -> dict[str, Any]:
        teams: dict[str, Any] = entry(order_id)["teams"]
        return teams.setdefault(  # type: ignore[no-any-return]
            color, {"steps_done": [], "steps_failed": [], "deliveries": [], "points": 0}
        )

    for event in report.get("order_history", []):
        order_id = event.get("order")
        if order_id is None:
            continue
        if event.get("event") == "activated":
            entry(order_id)["activated_at"] = event.get("game_time")
        elif event.get("team"):
            t = team(order_id, str(event["team"]).lower())
            t["deliveries"].append(
                {
                    "game_time": event.get("game_time"),
                    "product": event.get("product"),
                    "outcome": event.get("event"),
                    "points": event.get("points", 0),
                }
            )
            t["points"] += int(event.get("points", 0))
    for color, by_order in steps.items():
        for order_id, done in by_order.items():
            t = team(order_id, color)
            t["steps_done"], t["steps_failed"] = done["done"], done["failed"]
    for order_id in specs:
        entry(order_id)
    return [orders[k] for k in sorted(orders)]


def delivered(outcomes: list[dict[str, Any]], color: str) -> int:
    """Deliveries of ``color`` that scored points."""
    return sum(
        1
        for o in outcomes
        for d in o["teams"].get(color, {}).get("deliveries", [])
        if d.get("points", 0) > 0
    )
