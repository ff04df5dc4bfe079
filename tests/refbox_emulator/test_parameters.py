"""Game parameterisation (rules-2016.md 2.3, 4.1, 5.1, 5.2, 5.6): signals, rings, orders,
down periods, for any seed."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from refbox_emulator.parameters import TYPE_STRING_CHARS, generate_parameters
from refbox_emulator.products import ORDER_BASE_COLORS, Complexity, RingColor

seeds = st.integers(min_value=0, max_value=2**32 - 1)


@settings(deadline=None)
@given(seeds)
def test_signals_rings_and_down_periods(seed: int) -> None:
    p = generate_parameters(random.Random(seed))
    codes = list(p.light_codes.values())
    assert len(set(codes)) == 6 and set(codes) <= set(range(1, 8))
    strings = list(p.type_strings.values())
    assert len(set(strings)) == 6
    assert all(len(s) == 8 and set(s) <= set(TYPE_STRING_CHARS) for s in strings)
    rs1, rs2 = p.rs_colors["RS1"], p.rs_colors["RS2"]
    assert set(rs1) | set(rs2) == set(RingColor) and not set(rs1) & set(rs2)
    assert sorted(p.ring_costs.values()) == [0, 0, 1, 2]
    assert p.ring_costs[rs1[1]] == p.ring_costs[rs2[1]] == 0  # one free colour per RS
    assert {p.ring_costs[rs1[0]], p.ring_costs[rs2[0]]} == {1, 2}
    assert len(p.down_periods) == 2
    assert {pair[:2] for pair in p.down_periods} == {"RS", "CS"}
    for period in p.down_periods.values():
        assert 30 <= period.end - period.start <= 120
        assert period.start >= 1 and period.end <= 900


@settings(deadline=None)
@given(seeds)
def test_orders(seed: int) -> None:
    orders = {o.id: o for o in generate_parameters(random.Random(seed)).orders}
    assert sorted(orders) == list(range(1, 9))
    assert [orders[i].complexity for i in range(1, 9)] == [
        Complexity.C0, Complexity.C0, Complexity.C0, Complexity.C0,
        Complexity.C1, Complexity.C2, Complexity.C3, Complexity.C0,
    ]  # fmt: skip
    assert (orders[1].start, orders[1].end, orders[1].activation) == (0, 900, 0)
    assert (orders[8].start, orders[8].end, orders[8].activation) == (900, 1200, 900)
    assert orders[3].quantity == 2
    assert all(orders[i].quantity == 1 for i in (1, 2, 4, 5, 6, 7, 8))
    assert orders[7].activation == 0
    for o in orders.values():
        assert o.product.base in ORDER_BASE_COLORS
        assert len(set(o.product.rings)) == len(o.product.rings)
        assert 1 <= o.gate <= 3
        assert 0 <= o.activation <= o.start <= o.end
        if o.id != 8:
            assert o.end <= 900
    assert 200 <= orders[2].start <= 400 and 60 <= orders[2].end - orders[2].start <= 180
    assert 90 <= orders[5].end - orders[5].start <= 150
    assert orders[4].end <= 900


def test_same_seed_same_game() -> None:
    assert generate_parameters(random.Random(3)) == generate_parameters(random.Random(3))
    assert generate_parameters(random.Random(3)) != generate_parameters(random.Random(4))
