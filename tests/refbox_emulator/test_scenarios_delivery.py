"""Scenarios D01-D12 of rules-2016.md section 8.4 (delivery scoring, fixture F16).
Each runs twice, direct and over the network (the ``games`` fixture, conftest.py)."""

from __future__ import annotations

import pytest

from field_model import Team
from refbox_emulator import Phase
from refbox_emulator.products import BaseColor, CapColor, RingColor
from tests.support.refbox_harness import GameBase, Games, f16_config, f16_fixture

pytestmark = pytest.mark.timeout(60)
CYAN, MAGENTA = Team.CYAN, Team.MAGENTA
BLACK, RED, SILVER = BaseColor.BLACK, BaseColor.RED, BaseColor.SILVER
GREY, CAP_BLACK = CapColor.GREY, CapColor.BLACK
BLUE, GREEN, ORANGE, YELLOW = RingColor.BLUE, RingColor.GREEN, RingColor.ORANGE, RingColor.YELLOW


def delivered(g: GameBase, order: int, team: Team) -> int:
    return g.box.orders.orders[order].delivered[team]


def test_D01_standing_order_then_too_many(games: Games) -> None:
    g = games.production()
    g.run_until(8)
    g.ds(CYAN, 2)
    mark = g.mark()
    g.deliver(CYAN, BLACK, (), GREY)
    assert sorted(g.points_since(mark)) == [10, 20]
    g.tick()
    g.ds(CYAN, 2)
    mark = g.mark()
    g.deliver(CYAN, BLACK, (), GREY)
    assert g.points_since(mark) == [1]
    assert delivered(g, 1, CYAN) == 2


def test_D02_too_early_is_a_zero_point_event(games: Games) -> None:
    g = games.production()
    g.run_until(200)
    g.ds(CYAN, 2)
    mark = g.mark()
    g.deliver(CYAN, BLACK, (YELLOW,), GREY)
    assert g.points_since(mark) == [0]
    assert "too early" in g.box.scoreboard.events[-1].reason
    assert delivered(g, 5, CYAN) == 0


def test_D03_c1_in_window(games: Games) -> None:
    g = games.production()
    g.run_until(600)
    g.ds(CYAN, 2)
    mark = g.mark()
    g.deliver(CYAN, BLACK, (YELLOW,), GREY)
    assert sorted(g.points_since(mark)) == [5, 10, 10, 20]
    assert delivered(g, 5, CYAN) == 1


def test_D04_c2_in_window(games: Games) -> None:
    g = games.production(at=700)
    g.ds(CYAN, 2)
    mark = g.mark()
    g.deliver(CYAN, SILVER, (BLUE, YELLOW), CAP_BLACK)
    assert sorted(g.points_since(mark)) == [5, 10, 20, 20, 30]
    assert sum(g.points_since(mark)) == 85


def test_D05_c3_equal_cost_rings_collapse(games: Games) -> None:
    g = games.production(at=700)
    g.run_until(702)
    g.ds(CYAN, 3)
    mark = g.mark()
    g.deliver(CYAN, SILVER, (GREEN, YELLOW, ORANGE), CAP_BLACK)
    assert sorted(g.points_since(mark)) == [5, 10, 10, 20, 80]
    assert sum(g.points_since(mark)) == 125


def test_D05_distinct_point_events_switch_gives_rulebook_130(games: Games) -> None:
    g = games.new(f16_config(strict={"distinct_point_events": True}))
    g.start()
    g.set_phase(Phase.PRODUCTION)  # the referee skips ahead
    g.run_until(702)
    g.ds(CYAN, 3)
    g.deliver(CYAN, SILVER, (GREEN, YELLOW, ORANGE), CAP_BLACK)
    assert g.points(CYAN) == 130


def test_D06_late_deliveries_then_too_many(games: Games) -> None:
    g = games.production()
    g.run_until(553.5)
    g.ds(MAGENTA, 3)
    mark = g.mark()
    g.deliver(MAGENTA, SILVER, (), CAP_BLACK)
    assert sorted(g.points_since(mark)) == [10, 14]  # L = 4.5 s
    g.run_until(571)
    g.ds(MAGENTA, 3)
    mark = g.mark()
    g.deliver(MAGENTA, SILVER, (), CAP_BLACK)
    assert sorted(g.points_since(mark)) == [5, 10]
    g.tick()
    g.ds(MAGENTA, 3)
    mark = g.mark()
    g.deliver(MAGENTA, SILVER, (), CAP_BLACK)
    assert g.points_since(mark) == [1]
    assert delivered(g, 3, MAGENTA) == 3


def test_D07_wrong_gate(games: Games) -> None:
    g = games.production(at=380)
    g.run_until(382)
    g.ds(CYAN, 2)
    mark = g.mark()
    g.deliver(CYAN, RED, (), CAP_BLACK)
    assert g.points_since(mark) == [1]
    assert delivered(g, 2, CYAN) == 0


def test_D08_unprepared_ds_is_a_wildcard_gate(games: Games) -> None:
    g = games.production(at=380)
    mark = g.mark()
    g.deliver(MAGENTA, RED, (), CAP_BLACK)
    assert sum(g.points_since(mark)) == 30
    assert delivered(g, 2, MAGENTA) == 1


def test_D09_no_order_with_these_colours(games: Games) -> None:
    g = games.production(at=700)
    mark = g.mark()
    g.deliver(CYAN, SILVER, (YELLOW, BLUE), CAP_BLACK)
    assert g.points_since(mark) == []
    assert "Invalid Order delivered" in g.attentions()
    assert g.box.desk.pending == []


def test_D10_pending_delivery_scores_when_overtime_order_activates(games: Games) -> None:
    g = games.production(at=380)
    g.run_until(381)
    g.ds(CYAN, 3)
    delivered_at = g.t
    mark = g.mark()
    g.deliver(CYAN, RED, (), CAP_BLACK)
    assert g.points_since(mark) == []
    assert len(g.box.desk.pending) == 1
    g.run_until(899.99)
    assert g.points_since(mark) == []
    g.run_until(900)
    assert g.box.flow.overtime
    assert sorted(g.points_since(mark)) == [10, 20]
    assert {e.game_time for e in g.box.scoreboard.events[mark:]} == {delivered_at}
    assert delivered(g, 8, CYAN) == 1
    g.tick()
    assert g.box.points[CYAN] == 30


def test_D11_in_window_preferred_over_late_and_too_early(games: Games) -> None:
    fixture = f16_fixture()
    orders = []
    for o in fixture.orders:
        if o.id == 2:
            o = o.model_copy(update={"base": SILVER, "gate": 3, "start": 560, "end": 700})
        elif o.id == 4:
            o = o.model_copy(update={"base": SILVER, "activation": 0})
        orders.append(o)
    g = games.new(f16_config(fixture=fixture.model_copy(update={"orders": orders})))
    g.start()
    g.run_until(601, Phase.PRODUCTION)
    g.ds(CYAN, 3)
    mark = g.mark()
    g.deliver(CYAN, SILVER, (), CAP_BLACK)
    assert sorted(g.points_since(mark)) == [10, 20]
    assert (delivered(g, 2, CYAN), delivered(g, 3, CYAN), delivered(g, 4, CYAN)) == (1, 0, 0)


def test_D12_ds_gate_is_consumed_by_a_delivery(games: Games) -> None:
    g = games.production()
    g.run_until(10)
    g.ds(MAGENTA, 2)
    mark = g.mark()
    g.deliver(MAGENTA, BLACK, (), GREY)
    assert sum(g.points_since(mark)) == 30
    assert g.box.machines["M-DS"].ds_last_gate is None
    g.tick()
    mark = g.mark()
    g.deliver(MAGENTA, BLACK, (), GREY)
    assert g.points_since(mark) == [1]


def test_D12_consumed_gate_is_a_wildcard_for_the_next_report(games: Games) -> None:
    # Gate 2 still in use would make RED/BLACK a wrong-gate +1; the wildcard finds order 2.
    g = games.production(at=380)
    g.ds(MAGENTA, 2)
    g.deliver(MAGENTA, BLACK, (), GREY)
    g.tick()
    mark = g.mark()
    g.deliver(MAGENTA, RED, (), CAP_BLACK)
    assert sum(g.points_since(mark)) == 30
    assert delivered(g, 2, MAGENTA) == 1
