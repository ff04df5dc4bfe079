"""Orders: their generation at game start (rules-2016.md section 5.1) and their run-time state
(activation on time, quantities delivered per team)."""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from field_model import Team
from refbox_emulator.products import (
    ORDER_BASE_COLORS,
    CapColor,
    Complexity,
    Product,
    RingColor,
)

PRODUCTION_END = 900  # order windows are clipped to the regular production time


@dataclass(frozen=True, slots=True)
class OrderSpec:
    """One order as generated at game start; times are integer production seconds."""

    id: int
    product: Product
    quantity: int
    start: int
    end: int
    gate: int
    activation: int

    @property
    def complexity(self) -> Complexity:
        """The product's complexity."""
        return self.product.complexity


@dataclass(frozen=True, slots=True)
class _OrderTemplate:
    id: int
    complexity: Complexity
    quantity: int
    start: tuple[int, int]
    duration: tuple[int, int]
    lead: tuple[int, int]
    overtime: bool = False


# The refbox's 2016 order table (section 5.1): start range, duration range, activation lead.
_TEMPLATES: tuple[_OrderTemplate, ...] = (
    _OrderTemplate(1, Complexity.C0, 1, (0, 0), (900, 900), (900, 900)),
    _OrderTemplate(2, Complexity.C0, 1, (200, 400), (60, 180), (120, 240)),
    _OrderTemplate(3, Complexity.C0, 2, (300, 700), (60, 180), (120, 240)),
    _OrderTemplate(4, Complexity.C0, 1, (700, 900), (60, 180), (120, 240)),
    _OrderTemplate(5, Complexity.C1, 1, (500, 700), (90, 150), (300, 500)),
    _OrderTemplate(6, Complexity.C2, 1, (600, 720), (120, 180), (480, 780)),
    _OrderTemplate(7, Complexity.C3, 1, (600, 720), (120, 180), (900, 900)),
    _OrderTemplate(8, Complexity.C0, 1, (900, 900), (300, 300), (0, 0), overtime=True),
)


def generate_orders(rng: random.Random) -> tuple[OrderSpec, ...]:
    """The eight orders of a 2016 game with random colours, gates and windows."""
    orders = []
    for t in _TEMPLATES:
        base = rng.choice(ORDER_BASE_COLORS)
        cap = rng.choice(tuple(CapColor))
        gate = rng.randint(1, 3)
        rings = tuple(rng.sample(tuple(RingColor), int(t.complexity)))
        start = rng.randint(*t.start)
        duration = rng.randint(*t.duration)
        end = start + duration
        if end > PRODUCTION_END and not t.overtime:
            start, end = PRODUCTION_END - duration, PRODUCTION_END
        activation = max(0, start - rng.randint(*t.lead))
        orders.append(
            OrderSpec(
                id=t.id,
                product=Product(base, rings, cap),
                quantity=t.quantity,
                start=start,
                end=end,
                gate=gate,
                activation=activation,
            )
        )
    return tuple(orders)


@dataclass(slots=True)
class Order:
    """Run-time state of an order: activation and per-team delivered quantity."""

    spec: OrderSpec
    active: bool = False
    delivered: dict[Team, int] = field(default_factory=lambda: {Team.CYAN: 0, Team.MAGENTA: 0})

    @property
    def id(self) -> int:
        """The order id (1..8 in 2016)."""
        return self.spec.id

    def remaining(self, team: Team) -> int:
        """How many more products the team may deliver for this order in full."""
        return self.spec.quantity - self.delivered[team]


class GameOrders:
    """All orders of a game; activates them on production time."""

    def __init__(self, specs: tuple[OrderSpec, ...]) -> None:
        self.orders: dict[int, Order] = {s.id: Order(s) for s in specs}

    def activate_due(self, game_time: float) -> list[Order]:
        """Activate every inactive order whose activation time has come; return them.
        Called on RUNNING production ticks only. Orders never deactivate."""
        due = [o for o in self.orders.values() if not o.active and game_time >= o.spec.activation]
        for order in due:
            order.active = True
        return due

    def active(self) -> list[Order]:
        """The active orders, the only ones published in OrderInfo."""
        return [o for o in self.orders.values() if o.active]

    def matching(self, product: Product) -> list[Order]:
        """Orders (active or not) asking for exactly this product."""
        return [o for o in self.orders.values() if o.spec.product == product]
