"""The game report: point events, machine and order history, final score."""

from __future__ import annotations

import json

from field_model import Team
from refbox_emulator import Phase
from refbox_emulator.products import BaseColor, CapColor, RingColor
from tests.support.refbox_harness import exploration_game


def test_report_of_a_played_game() -> None:
    g = exploration_game()
    g.report(Team.CYAN, ("C-BS", "BStype01", 9))
    g.run_until(10, Phase.PRODUCTION)
    g.ds(Team.CYAN, 2)
    g.deliver(Team.CYAN, BaseColor.BLACK, (), CapColor.GREY)
    g.deliver(Team.MAGENTA, BaseColor.SILVER, (RingColor.YELLOW,), CapColor.BLACK)
    report = g.box.game_report()
    data = json.loads(json.dumps(report.to_dict()))
    assert data["score"] == {"CYAN": 38, "MAGENTA": 0}
    assert data["teams"] == {"CYAN": "Carologistics", "MAGENTA": "Solidus"}
    first = data["point_events"][0]
    assert first == {"team": "CYAN", "phase": "EXPLORATION", "game_time": 0.0, "points": 5,
                     "reason": "Correct type reported for C-BS"}  # fmt: skip
    assert {e["points"] for e in data["point_events"] if e["phase"] == "PRODUCTION"} == {10, 20}
    ds = [h for h in data["machine_history"] if h["machine"] == "C-DS"]
    assert [h["to"] for h in ds] == ["PREPARED", "PROCESSING", "IDLE"]
    events = [(o["order"], o["event"]) for o in data["order_history"]]
    assert (1, "activated") in events and (1, "in window") in events
    assert (None, "invalid") in events
    text = report.summary()
    assert "Carologistics" in text and "38 points" in text
    assert "Correct zone reported for C-BS" in text
