"""The parameterisation of a game (rules-2016.md sections 2 and 2.3): everything the refbox
randomises once when the game leaves PRE_GAME. Either generated from a seeded RNG or injected
as a fixed configuration (a fixture such as F16)."""

from __future__ import annotations

import random
import string
from dataclasses import dataclass

from field_model import MACHINE_NAMES, Team
from refbox_emulator.lights import LIGHT_CODES
from refbox_emulator.orders import OrderSpec, generate_orders
from refbox_emulator.placement import PAIRS, draw_yaws, place_machines
from refbox_emulator.products import RingColor

TYPE_STRING_CHARS = "!#$-.:=@_" + string.digits + string.ascii_uppercase + string.ascii_lowercase
TYPE_STRING_LENGTH = 8
RING_STATIONS = ("RS1", "RS2")
CAP_STATIONS = ("CS1", "CS2")
DOWN_DURATION = (30, 120)


@dataclass(frozen=True, slots=True)
class DownPeriod:
    """A scheduled down time in production seconds, as the half-open interval [start, end)."""

    start: float
    end: float

    def contains(self, t: float) -> bool:
        """Whether production time ``t`` lies in the down time."""
        # Half-open on purpose: the 2016 refbox livelocks at t == end (Appendix B, quirk 3).
        return self.start <= t < self.end


@dataclass(frozen=True, slots=True)
class GameParameters:
    """Field, signals, rings, orders and down times of one game."""

    zones: dict[str, int]
    """Zone (1..24) per machine name."""
    cyan_yaw_deg: dict[str, float]
    """Emulator extension: yaw per cyan machine in degrees (multiple of 45)."""
    light_codes: dict[str, int]
    """Exploration light code (1..7) per pair (``BS`` .. ``CS2``)."""
    type_strings: dict[str, str]
    """Exploration type string per pair."""
    rs_colors: dict[str, tuple[RingColor, RingColor]]
    """The two ring colours of each ring station pair (``RS1``, ``RS2``)."""
    ring_costs: dict[RingColor, int]
    """Additional bases needed per ring colour."""
    orders: tuple[OrderSpec, ...]
    down_periods: dict[str, DownPeriod]
    """Scheduled down time per pair (the same for both teams)."""

    def __post_init__(self) -> None:
        missing = set(MACHINE_NAMES) - set(self.zones)
        if missing:
            raise ValueError(f"no zone for {', '.join(sorted(missing))}")
        if len(set(self.zones.values())) != len(self.zones):
            raise ValueError("two machines share a zone")
        if set(self.light_codes) != set(PAIRS) or set(self.type_strings) != set(PAIRS):
            raise ValueError(f"light codes and type strings are needed for {PAIRS}")
        if len(set(self.light_codes.values())) != len(PAIRS):
            raise ValueError("light codes must be distinct per pair")
        if set(self.rs_colors) != set(RING_STATIONS):
            raise ValueError("ring colours are needed for RS1 and RS2")
        if set(self.ring_costs) != set(RingColor):
            raise ValueError("a cost is needed for each ring colour")
        if len({o.id for o in self.orders}) != len(self.orders):
            raise ValueError("order ids must be distinct")
        for pair in self.down_periods:
            if pair not in PAIRS:
                raise ValueError(f"down period for unknown pair {pair!r}")

    def ring_station_of(self, team: Team, color: RingColor) -> str | None:
        """The machine of a team that offers a ring colour."""
        for pair, colors in self.rs_colors.items():
            if color in colors:
                return f"{team.prefix}-{pair}"
        return None


def draw_type_strings(rng: random.Random) -> dict[str, str]:
    """A distinct random 8-character type string per pair."""
    strings: dict[str, str] = {}
    while len(strings) < len(PAIRS):
        candidate = "".join(rng.choice(TYPE_STRING_CHARS) for _ in range(TYPE_STRING_LENGTH))
        if candidate not in strings.values():
            strings[PAIRS[len(strings)]] = candidate
    return strings


def draw_rings(
    rng: random.Random,
) -> tuple[dict[str, tuple[RingColor, RingColor]], dict[RingColor, int]]:
    """RS colours and ring costs: RS1 {r1, r2}, RS2 {r3, r4}; r1/r3 cost 2 and 1 in random
    order, r2 and r4 are free (section 5.2)."""
    r1, r2, r3, r4 = rng.sample(tuple(RingColor), 4)
    expensive, cheap = (r1, r3) if rng.random() < 0.5 else (r3, r1)
    costs = {expensive: 2, cheap: 1, r2: 0, r4: 0}
    return {"RS1": (r1, r2), "RS2": (r3, r4)}, costs


def draw_down_periods(rng: random.Random, production_end: int = 900) -> dict[str, DownPeriod]:
    """One RS pair and one CS pair go down, each for U{30..120} s starting in U{1..900-d}."""
    periods = {}
    for pair in (rng.choice(RING_STATIONS), rng.choice(CAP_STATIONS)):
        duration = rng.randint(*DOWN_DURATION)
        start = rng.randint(1, production_end - duration)
        periods[pair] = DownPeriod(float(start), float(start + duration))
    return periods


def generate_parameters(rng: random.Random) -> GameParameters:
    """A complete random parameterisation, as the refbox draws it when the game starts."""
    zones = place_machines(rng)
    codes = rng.sample(LIGHT_CODES, len(PAIRS))
    light_codes = dict(zip(PAIRS, codes, strict=True))
    type_strings = draw_type_strings(rng)
    rs_colors, ring_costs = draw_rings(rng)
    orders = generate_orders(rng)
    down = draw_down_periods(rng)
    return GameParameters(
        zones=zones,
        cyan_yaw_deg=draw_yaws(rng, zones),
        light_codes=light_codes,
        type_strings=type_strings,
        rs_colors=rs_colors,
        ring_costs=ring_costs,
        orders=orders,
        down_periods=down,
    )
