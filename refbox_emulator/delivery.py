"""Delivery scoring (rules-2016.md section 5.8), reproducing the refbox's precedence and quirks.

A delivery report by colours is judged against the orders: in window > late > wrong gate >
too early > too many; no matching order at all is invalid; anything else stays pending and is
judged again on every running production tick, with the points stamped with the original
delivery time (quirk 2). Gate 0 is a wildcard (quirk 5). The referee's by-id path
(``SetOrderDelivered``) has its own simpler rule.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from field_model import Team
from refbox_emulator import constants as c
from refbox_emulator.orders import GameOrders, Order
from refbox_emulator.products import Product, RingColor
from refbox_emulator.scoring import Award


class DeliveryOutcome(enum.StrEnum):
    """How a delivery report was judged."""

    IN_WINDOW = "in window"
    LATE = "late"
    WRONG_GATE = "wrong gate"
    TOO_EARLY = "too early"
    TOO_MANY = "too many"
    INVALID = "invalid"
    PENDING = "pending"


@dataclass(frozen=True, slots=True)
class DeliveryReport:
    """A product a team delivered: by colours (``product``) or, on the referee's by-id path,
    by ``order_id``. ``game_time`` is the production time the report was taken at."""

    team: Team
    game_time: float
    gate: int = 0
    product: Product | None = None
    order_id: int | None = None


@dataclass(frozen=True, slots=True)
class DeliveryVerdict:
    """The judgement of one report: its outcome, the order it counted for, the awards, and
    whether the team's delivered quantity of that order goes up."""

    report: DeliveryReport
    outcome: DeliveryOutcome
    order_id: int | None = None
    awards: tuple[Award, ...] = ()
    counts: bool = False


def lateness_points(lateness: float) -> int:
    """Points for a delivery ``lateness`` seconds after the window end."""
    if lateness >= c.LATE_FULL_WINDOW:
        return c.LATE_POINTS_AFTER_WINDOW
    return int(c.DELIVERY_POINTS - 1.5 * math.floor(lateness))


def _product_awards(team: Team, order: Order, ring_costs: dict[RingColor, int]) -> list[Award]:
    """Ring steps, pre-cap bonus and cap of an order's product (awarded at delivery)."""
    oid = order.id
    awards = []
    for ring in order.spec.product.rings:
        cost = ring_costs[ring]
        # No ring colour or position in the reason: equal-cost rings give identical events,
        # which the refbox counts once (quirk 1).
        awards.append(
            Award(team, c.RING_POINTS_BY_COST[cost], f"Mounted CC{cost} ring for order {oid}")
        )
    n_rings = len(order.spec.product.rings)
    if n_rings:
        awards.append(
            Award(
                team,
                c.PRE_CAP_POINTS_BY_RINGS[n_rings],
                f"Mounted last ring of C{n_rings} for order {oid}",
            )
        )
    awards.append(Award(team, c.CAP_POINTS, f"Mounted cap for order {oid}"))
    return awards


def judge_by_colors(
    report: DeliveryReport, orders: GameOrders, t: float, ring_costs: dict[RingColor, int]
) -> DeliveryVerdict:
    """Judge a delivery by colours at production time ``t`` (which is later than
    ``report.game_time`` when a pending report is judged again)."""
    assert report.product is not None
    team, g = report.team, report.gate
    matching = orders.matching(report.product)
    if not matching:
        return DeliveryVerdict(report, DeliveryOutcome.INVALID)
    usable = [o for o in matching if o.active and (g == 0 or g == o.spec.gate)]
    open_ = [o for o in usable if o.remaining(team) > 0]

    in_window = [o for o in open_ if o.spec.start <= t <= o.spec.end]
    if in_window:
        order = min(in_window, key=lambda o: (-o.remaining(team), o.spec.end, -o.id))
        awards = _product_awards(team, order, ring_costs)
        awards.append(Award(team, c.DELIVERY_POINTS, f"Delivered item for order {order.id}"))
        return DeliveryVerdict(report, DeliveryOutcome.IN_WINDOW, order.id, tuple(awards), True)

    late = [o for o in open_ if t > o.spec.end]
    if late:
        order = max(late, key=lambda o: o.id)
        lateness = t - order.spec.end
        awards = _product_awards(team, order, ring_costs)
        awards.append(
            Award(
                team,
                lateness_points(lateness),
                f"Delivered item for order {order.id} late ({lateness:.1f} s)",
            )
        )
        return DeliveryVerdict(report, DeliveryOutcome.LATE, order.id, tuple(awards), True)

    other_gate = [o for o in matching if o.active and o.spec.gate != g]
    if g != 0 and other_gate and not any(o.spec.gate == g for o in matching):
        order = max(other_gate, key=lambda o: o.id)
        award = Award(
            team, c.WRONG_DELIVERY_POINTS, f"Delivered item for order {order.id} to wrong gate {g}"
        )
        return DeliveryVerdict(report, DeliveryOutcome.WRONG_GATE, order.id, (award,))

    early = [o for o in usable if t < o.spec.start]
    if early:
        order = max(early, key=lambda o: o.id)
        award = Award(team, 0, f"Delivered item for order {order.id} too early")
        return DeliveryVerdict(report, DeliveryOutcome.TOO_EARLY, order.id, (award,))

    full = [o for o in usable if o.remaining(team) <= 0]
    if full:
        order = max(full, key=lambda o: o.id)
        award = Award(
            team, c.WRONG_DELIVERY_POINTS, f"Delivered item for order {order.id} (too many)"
        )
        return DeliveryVerdict(report, DeliveryOutcome.TOO_MANY, order.id, (award,), True)

    return DeliveryVerdict(report, DeliveryOutcome.PENDING)


def judge_by_id(
    report: DeliveryReport, orders: GameOrders, t: float, ring_costs: dict[RingColor, int]
) -> DeliveryVerdict:
    """Judge the referee's delivery of a given order: scored only inside the window of an
    active order (no pre-cap bonus, ring points cost x 2); otherwise pending."""
    assert report.order_id is not None
    order = orders.orders.get(report.order_id)
    if order is None:
        return DeliveryVerdict(report, DeliveryOutcome.INVALID, report.order_id)
    if not (order.active and order.spec.start <= t <= order.spec.end):
        return DeliveryVerdict(report, DeliveryOutcome.PENDING, order.id)
    team, oid = report.team, order.id
    if order.remaining(team) <= 0:
        award = Award(team, c.WRONG_DELIVERY_POINTS, f"Delivered item for order {oid} (too many)")
        return DeliveryVerdict(report, DeliveryOutcome.TOO_MANY, oid, (award,), True)
    awards = [
        Award(team, c.DELIVERY_POINTS, f"Delivered item for order {oid}"),
        Award(team, c.CAP_POINTS, f"Mounted cap for order {oid}"),
    ]
    for ring in order.spec.product.rings:
        cost = ring_costs[ring]
        awards.append(
            Award(
                team, cost * c.BY_ID_RING_POINTS_PER_COST, f"Mounted CC{cost} ring for order {oid}"
            )
        )
    awards.append(Award(team, 0, f"Mounted last ring for order {oid}"))
    return DeliveryVerdict(report, DeliveryOutcome.IN_WINDOW, oid, tuple(awards), True)


@dataclass(slots=True)
class DeliveryDesk:
    """Judges delivery reports and keeps the pending ones for re-judging every tick."""

    orders: GameOrders
    ring_costs: dict[RingColor, int]
    pending: list[DeliveryReport] = field(default_factory=list)

    def submit(self, report: DeliveryReport, t: float) -> DeliveryVerdict:
        """Judge a new report at production time ``t``; pending reports are kept."""
        verdict = self._judge(report, t)
        if verdict.outcome is DeliveryOutcome.PENDING:
            self.pending.append(report)
        else:
            self._count(verdict)
        return verdict

    def rejudge(self, t: float) -> list[DeliveryVerdict]:
        """Judge every pending report again; return the ones that are decided now."""
        decided, still = [], []
        for report in self.pending:
            verdict = self._judge(report, t)
            if verdict.outcome is DeliveryOutcome.PENDING:
                still.append(report)
            else:
                self._count(verdict)
                decided.append(verdict)
        self.pending = still
        return decided

    def _judge(self, report: DeliveryReport, t: float) -> DeliveryVerdict:
        if report.order_id is not None:
            return judge_by_id(report, self.orders, t, self.ring_costs)
        return judge_by_colors(report, self.orders, t, self.ring_costs)

    def _count(self, verdict: DeliveryVerdict) -> None:
        if verdict.counts and verdict.order_id is not None:
            self.orders.orders[verdict.order_id].delivered[verdict.report.team] += 1
