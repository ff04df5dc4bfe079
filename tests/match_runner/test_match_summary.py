"""The match summary from a game report and the teamservers' stores, without processes: the
criteria of section 7.1.2, when all machines were reported, and per order what was built."""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

import pytest

from match_runner.match.criteria import exploration_criteria
from match_runner.match.orders import order_outcomes
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.match.summary import build_summary, summary_table

MACHINES = ["C-BS", "C-DS", "C-RS1", "C-RS2", "C-CS1", "C-CS2"]


Entry = dict[str, Any]


def _event(team: str, t: float, points: int, reason: str, phase: str = "EXPLORATION") -> Entry:
    return {"team": team, "phase": phase, "game_time": t, "points": points, "reason": reason}


def _report(events: list[Entry], orders: list[Entry] | None = None) -> Entry:
    return {
        "phase": "POST_GAME",
        "game_time": 12.0,
        "score": {"CYAN": 40, "MAGENTA": 3},
        "phase_totals": {"CYAN": {"EXPLORATION": 35, "PRODUCTION": 5}, "MAGENTA": {}},
        "point_events": events,
        "order_history": orders or [],
    }


def test_criteria_count_the_scored_reports_of_the_team_and_phase_only() -> None:
    events = [
        _event("CYAN", 1.0, 3, "Correct zone reported for C-BS"),
        _event("CYAN", 2.0, 5, "Correct type reported for C-BS"),
        _event("CYAN", 3.0, -2, "Wrong zone reported for C-DS"),
        _event("CYAN", 4.0, -4, "Wrong type reported for C-DS"),
        _event("CYAN", 5.0, 5, "Correct type reported for C-RS1"),
        _event("MAGENTA", 5.0, 3, "Correct zone reported for M-BS"),
        _event("CYAN", 6.0, 20, "Delivered C0", phase="PRODUCTION"),
    ]
    c = exploration_criteria(_report(events), "CYAN")
    assert (c.zr, c.zw, c.lr, c.lw) == (1, 1, 2, 1)
    assert (c.pz, c.pl, c.p) == (3 - 2, 10 - 4, 1 + 6)
    assert (c.rz, c.rl) == (2, 3)
    assert c.acc_z == pytest.approx(0.5) and c.acc_l == pytest.approx(2 / 3)
    assert c.refbox_points == 35  # the referee box's own total, given beside
    assert c.all_reported_at is None  # zone and type of four machines never came
    m = exploration_criteria(_report(events), "MAGENTA")
    assert (m.zr, m.rl, m.acc_l) == (1, 0, None)


def test_all_reported_at_is_the_time_the_twelfth_field_scored() -> None:
    events = []
    for i, name in enumerate(MACHINES):
        events.append(_event("CYAN", 10.0 + i, 3, f"Correct zone reported for {name}"))
        verdict = "Wrong" if name == "C-DS" else "Correct"
        events.append(_event("CYAN", 30.0 + i, 5, f"{verdict} type reported for {name}"))
    c = exploration_criteria(_report(events), "CYAN")
    assert c.all_reported_at == 35.0
    assert (c.zr, c.lr, c.lw, c.acc_z) == (6, 5, 1, 1.0)
    assert c.to_dict()["P"] == 18 + 25 - 4


def _store(path: Path, orders: list[tuple[Any, ...]], tasks: list[tuple[str, int | None]]) -> Path:
    with sqlite3.connect(path) as db:
        db.execute(
            "CREATE TABLE product_orders (id, complexity, delivery_period_begin, "
            "delivery_period_end, base_color, cap_color, ring1, ring2, ring3, "
            "quantity_requested, delivery_gate)"
        )
        db.executemany("INSERT INTO product_orders VALUES (?,?,?,?,?,?,?,?,?,?,?)", orders)
        db.execute("CREATE TABLE tasks (task_id, decision_key, success)")
        db.executemany(
            "INSERT INTO tasks VALUES (?,?,?)", [(i, k, s) for i, (k, s) in enumerate(tasks)]
        )
    return path


def test_orders_join_the_store_steps_with_the_referee_box_judgement(tmp_path: Path) -> None:
    cyan = _store(
        tmp_path / "cyan.sqlite",
        [(1, 0, 300, 480, 2, 2, None, None, None, 1, 2),
         (2, 1, 500, 700, 1, 1, 3, None, None, 1, 1)],
        [("p1-o1-cap", 1), ("p1-o1-carrier", 1), ("p1-o1-base", 0), ("p1-o1-base", 1),
         ("p1-o1-capping", 1), ("p1-o1-deliver", 1), ("explore-z3", 1), ("p2-o2-base", None)],
    )  # fmt: skip
    history = [
        {"game_time": 0.0, "order": 1, "event": "activated", "team": None, "points": 0},
        {"game_time": 0.0, "order": 2, "event": "activated", "team": None, "points": 0},
        {"game_time": 320.5, "order": 1, "event": "in window", "team": "CYAN", "points": 20,
         "product": "BLACK/-/GREY"},
    ]  # fmt: skip
    orders = order_outcomes(_report([], history), {"cyan": cyan, "magenta": tmp_path / "none"})
    assert [o["order"] for o in orders] == [1, 2]
    first = orders[0]
    assert first["product"]["base"] == "BLACK" and first["product"]["cap"] == "GREY"
    assert first["product"]["window"] == [300, 480] and first["product"]["gate"] == 2
    team = first["teams"]["cyan"]
    assert team["steps_done"] == ["cap", "carrier", "base", "capping", "deliver"]
    assert team["steps_failed"] == ["base"]
    assert team["deliveries"][0]["points"] == 20 and team["points"] == 20
    assert orders[1]["product"]["rings"] == ["ORANGE"] and orders[1]["teams"] == {}
    settings = MatchSettings(run_dir=tmp_path, teams=(TeamEntry("Carologistics", "cyan"),))
    summary = build_summary(
        settings, _report([], history), {"cyan": cyan}, {"played": True, "wall_seconds": 3.0}
    )
    assert summary["teams"]["cyan"]["products_delivered"] == 1
    assert summary["teams"]["cyan"]["points_by_phase"] == {"exploration": 35, "production": 5}
    table = summary_table(summary)
    assert "order  1 C0 BLACK GREY" in table and "in window +20 at 320.50" in table
