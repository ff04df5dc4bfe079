"""Delivery judgement (rules-2016.md 5.8) on hand-made orders."""

from __future__ import annotations

import pytest

from field_model import Team
from refbox_emulator.delivery import (
    DeliveryDesk,
    DeliveryOutcome,
    DeliveryReport,
    DeliveryVerdict,
    judge_by_colors,
    lateness_points,
)
from refbox_emulator.orders import GameOrders, OrderSpec
from refbox_emulator.products import BaseColor, CapColor, Product, RingColor
from refbox_emulator.scoring import Award

CYAN = Team.CYAN
COSTS = {RingColor.BLUE: 2, RingColor.GREEN: 1, RingColor.ORANGE: 0, RingColor.YELLOW: 0}
C0 = Product(BaseColor.RED, (), CapColor.BLACK)


def game_orders(*specs: tuple[int, int, int, int, int]) -> GameOrders:
    """Orders of product C0: (id, quantity, start, end, gate), all active."""
    orders = GameOrders(tuple(OrderSpec(i, C0, q, s, e, g, 0) for i, q, s, e, g in specs))
    orders.activate_due(0)
    return orders


def judge(orders: GameOrders, t: float, gate: int = 0, product: Product = C0):  # type: ignore[no-untyped-def]
    return judge_by_colors(DeliveryReport(CYAN, t, gate, product=product), orders, t, COSTS)


@pytest.mark.parametrize(
    ("lateness", "points"),
    [(0.0, 20), (0.99, 20), (1.0, 18), (2.5, 17), (3, 15), (4.5, 14), (5, 12), (6, 11),
     (7, 9), (8, 8), (9.99, 6), (10.0, 5), (300, 5)],
)  # fmt: skip
def test_lateness_points(lateness: float, points: int) -> None:
    assert lateness_points(lateness) == points


def test_in_window_prefers_most_remaining_then_earliest_end_then_highest_id() -> None:
    assert judge(game_orders((1, 1, 0, 900, 1), (2, 2, 0, 900, 1)), 10).order_id == 2
    assert judge(game_orders((1, 1, 0, 800, 1), (2, 1, 0, 900, 1)), 10).order_id == 1
    assert judge(game_orders((1, 1, 0, 900, 1), (2, 1, 0, 900, 1)), 10).order_id == 2


@pytest.mark.parametrize(
    ("specs", "delivered", "chosen"),
    [
        # More remaining wins over an earlier end (and over the higher id).
        (((1, 2, 0, 900, 1), (2, 1, 0, 800, 1)), {}, 1),
        (((1, 1, 0, 800, 1), (2, 2, 0, 900, 1)), {}, 2),
        # Remaining, not requested: order 1 asked for 3 but has 1 left, order 2 has 2 left.
        (((1, 3, 0, 800, 1), (2, 2, 0, 900, 1)), {1: 2}, 2),
        # Equal remaining (2 and 2): the earlier end wins over the higher id.
        (((1, 3, 0, 800, 1), (2, 2, 0, 900, 1)), {1: 1}, 1),
        # Equal remaining and end: the highest id.
        (((1, 2, 0, 900, 1), (2, 2, 0, 900, 1), (3, 1, 0, 900, 1)), {}, 2),
    ],
)
def test_in_window_tie_breaks_separate_the_three_keys(
    specs: tuple[tuple[int, int, int, int, int], ...], delivered: dict[int, int], chosen: int
) -> None:
    """rules-2016.md 5.8 case 1: most remaining, then earliest end, then highest id."""
    orders = game_orders(*specs)
    for oid, count in delivered.items():
        orders.orders[oid].delivered[CYAN] = count
    verdict = judge(orders, 10)
    assert (verdict.outcome, verdict.order_id) == (DeliveryOutcome.IN_WINDOW, chosen)


def test_precedence_in_window_over_late_over_wrong_gate_over_early_over_too_many() -> None:
    orders = game_orders((1, 1, 0, 100, 2), (2, 1, 200, 300, 2))
    assert judge(orders, 150, gate=2).outcome is DeliveryOutcome.LATE
    assert judge(orders, 50, gate=2).outcome is DeliveryOutcome.IN_WINDOW
    assert judge(orders, 50, gate=3).outcome is DeliveryOutcome.WRONG_GATE
    orders.orders[1].delivered[CYAN] = 1
    assert judge(orders, 150, gate=2).outcome is DeliveryOutcome.TOO_EARLY
    orders.orders[2].delivered[CYAN] = 1
    verdict = judge(orders, 350, gate=0)
    assert (verdict.outcome, verdict.counts) == (DeliveryOutcome.TOO_MANY, True)


def test_wrong_gate_needs_no_matching_order_with_that_gate() -> None:
    orders = GameOrders((OrderSpec(1, C0, 1, 0, 900, 1, 0), OrderSpec(2, C0, 1, 900, 1200, 3, 900)))
    orders.activate_due(0)
    assert judge(orders, 10, gate=3).outcome is DeliveryOutcome.PENDING
    assert judge(orders, 10, gate=2).outcome is DeliveryOutcome.WRONG_GATE


def test_no_matching_order_is_invalid() -> None:
    other = Product(BaseColor.BLACK, (), CapColor.GREY)
    assert (
        judge(game_orders((1, 1, 0, 900, 1)), 10, product=other).outcome is DeliveryOutcome.INVALID
    )


def test_pending_report_is_decided_when_an_order_activates_with_the_original_time() -> None:
    orders = GameOrders((OrderSpec(1, C0, 1, 100, 200, 1, 50),))
    desk = DeliveryDesk(orders, COSTS)
    assert (
        desk.submit(DeliveryReport(CYAN, 20.0, 1, product=C0), 20.0).outcome
        is DeliveryOutcome.PENDING
    )
    assert desk.rejudge(40.0) == []
    orders.activate_due(50.0)
    (verdict,) = desk.rejudge(50.0)
    assert verdict.outcome is DeliveryOutcome.TOO_EARLY
    assert verdict.report.game_time == 20.0
    assert desk.pending == []


def test_ring_points_collapse_only_through_identical_reasons() -> None:
    product = Product(BaseColor.SILVER, (RingColor.ORANGE, RingColor.YELLOW), CapColor.BLACK)
    orders = GameOrders((OrderSpec(6, product, 1, 0, 900, 2, 0),))
    orders.activate_due(0)
    verdict = judge(orders, 10, product=product)
    ring_awards = [a for a in verdict.awards if "ring for" in a.reason]
    assert len(ring_awards) == 2 and ring_awards[0] == ring_awards[1]


def test_by_id_path_scores_in_window_only() -> None:
    product = Product(BaseColor.SILVER, (RingColor.BLUE, RingColor.YELLOW), CapColor.BLACK)
    orders = GameOrders((OrderSpec(6, product, 1, 100, 200, 2, 0),))
    orders.activate_due(0)
    desk = DeliveryDesk(orders, COSTS)
    early = desk.submit(DeliveryReport(CYAN, 50.0, order_id=6), 50.0)
    assert early.outcome is DeliveryOutcome.PENDING
    (verdict,) = desk.rejudge(100.0)
    assert sorted(a.points for a in verdict.awards) == [0, 0, 4, 10, 20]  # no pre-cap bonus
    assert orders.orders[6].delivered[CYAN] == 1
    again = desk.submit(DeliveryReport(CYAN, 150.0, order_id=6), 150.0)
    assert [a.points for a in again.awards] == [1]
    assert orders.orders[6].delivered[CYAN] == 2
    assert (
        desk.submit(DeliveryReport(CYAN, 150.0, order_id=99), 150.0).outcome
        is DeliveryOutcome.INVALID
    )


def test_by_id_verdicts_in_full() -> None:
    """The referee's by-id path: every field of each verdict (window inclusive at both ends)."""
    product = Product(BaseColor.SILVER, (RingColor.BLUE, RingColor.YELLOW), CapColor.BLACK)
    orders = GameOrders((OrderSpec(6, product, 1, 100, 200, 2, 0),))
    orders.activate_due(0)
    desk = DeliveryDesk(orders, COSTS)
    unknown = DeliveryReport(CYAN, 150.0, order_id=99)
    assert desk.submit(unknown, 150.0) == DeliveryVerdict(unknown, DeliveryOutcome.INVALID, 99)
    early = DeliveryReport(CYAN, 99.0, order_id=6)
    assert desk.submit(early, 99.0) == DeliveryVerdict(early, DeliveryOutcome.PENDING, 6)
    desk.pending.clear()
    at_end = DeliveryReport(CYAN, 200.0, order_id=6)
    assert desk.submit(at_end, 200.0) == DeliveryVerdict(
        at_end,
        DeliveryOutcome.IN_WINDOW,
        6,
        (
            Award(CYAN, 20, "Delivered item for order 6"),
            Award(CYAN, 10, "Mounted cap for order 6"),
            Award(CYAN, 4, "Mounted CC2 ring for order 6"),  # cost 2 x 2 points
            Award(CYAN, 0, "Mounted CC0 ring for order 6"),
            Award(CYAN, 0, "Mounted last ring for order 6"),
        ),
        True,
    )
    again = DeliveryReport(Team.MAGENTA, 150.0, order_id=6)
    orders.orders[6].delivered[Team.MAGENTA] = 1
    assert desk.submit(again, 150.0) == DeliveryVerdict(
        again,
        DeliveryOutcome.TOO_MANY,
        6,
        (Award(Team.MAGENTA, 1, "Delivered item for order 6 (too many)"),),
        True,
    )
    late = DeliveryReport(CYAN, 200.5, order_id=6)
    assert desk.submit(late, 200.5).outcome is DeliveryOutcome.PENDING


def test_the_window_includes_its_start_and_its_end() -> None:
    """rules-2016.md 5.8: in window is start <= t <= end; late is t > end; early t < start."""
    orders = game_orders((1, 1, 100, 200, 1))
    for t, outcome in [
        (99.999, DeliveryOutcome.TOO_EARLY),
        (100.0, DeliveryOutcome.IN_WINDOW),
        (200.0, DeliveryOutcome.IN_WINDOW),
        (200.001, DeliveryOutcome.LATE),
    ]:
        verdict = judge(orders, t, gate=1)
        assert (verdict.outcome, verdict.order_id) == (outcome, 1), t


def test_late_and_early_deliveries_name_the_highest_order_id_with_the_refbox_texts() -> None:
    late = judge(game_orders((1, 1, 0, 100, 1), (3, 1, 0, 50, 1), (2, 1, 0, 80, 1)), 105.0)
    assert (late.outcome, late.order_id) == (DeliveryOutcome.LATE, 3)
    assert late.awards[-1] == Award(CYAN, 5, "Delivered item for order 3 late (55.0 s)")
    early = judge(game_orders((1, 1, 300, 400, 1), (3, 1, 200, 400, 1), (2, 1, 500, 600, 1)), 105.0)
    assert (early.outcome, early.order_id) == (DeliveryOutcome.TOO_EARLY, 3)
    assert early.awards == (Award(CYAN, 0, "Delivered item for order 3 too early"),)


def test_a_late_product_with_rings_gets_its_ring_and_cap_points_for_its_order() -> None:
    c1 = Product(BaseColor.RED, (RingColor.GREEN,), CapColor.BLACK)
    orders = GameOrders((OrderSpec(4, c1, 1, 0, 100, 1, 0),))
    orders.activate_due(0)
    verdict = judge(orders, 102.5, product=c1)
    assert (verdict.outcome, verdict.order_id) == (DeliveryOutcome.LATE, 4)
    assert verdict.awards == (
        Award(CYAN, 10, "Mounted CC1 ring for order 4"),
        Award(CYAN, 10, "Mounted last ring of C1 for order 4"),
        Award(CYAN, 10, "Mounted cap for order 4"),
        Award(CYAN, 17, "Delivered item for order 4 late (2.5 s)"),
    )


def test_a_wrong_gate_names_the_active_order_and_needs_one() -> None:
    orders = game_orders((1, 1, 0, 900, 1), (2, 1, 0, 900, 2))
    verdict = judge(orders, 10, gate=3)
    assert (verdict.outcome, verdict.order_id) == (DeliveryOutcome.WRONG_GATE, 2)
    assert verdict.awards == (Award(CYAN, 1, "Delivered item for order 2 to wrong gate 3"),)
    # the only matching order with another gate is not active yet: no wrong gate, pending
    waiting = GameOrders((OrderSpec(1, C0, 1, 100, 900, 2, 50),))
    assert judge(waiting, 10, gate=3).outcome is DeliveryOutcome.PENDING


def test_a_full_order_at_its_window_start_is_too_many_not_too_early() -> None:
    """Too early needs t < start (rules-2016.md 5.8 case 4); at the start a full order is too
    many (+1, counted)."""
    orders = game_orders((5, 1, 100, 200, 1))
    orders.orders[5].delivered[CYAN] = 1
    verdict = judge(orders, 100.0, gate=1)
    assert (verdict.outcome, verdict.order_id, verdict.counts) == (
        DeliveryOutcome.TOO_MANY, 5, True
    )  # fmt: skip
    assert verdict.awards == (Award(CYAN, 1, "Delivered item for order 5 (too many)"),)
