"""Lamp patterns of a machine's signal tower, as the 2016 exploration phase uses them.

A *combination* is which of the three lamps emit light in one image: a 3-bit code
``4 * red + 2 * yellow + green``. The seven exploration codes of the 2016 rules (1 G, 2 Y, 3 G+Y,
4 R, 5 R+G, 6 R+Y, 7 R+Y+G; rules-2016.md section 4.1) are exactly these bit codes; code 0 (all
dark) is not a pattern but occurs in single frames of blinking lamps and when lights are off.
A *pattern over frames* gives each lamp ON, OFF or BLINK (:mod:`robot_agent.vision.temporal`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Protocol

from field_model.lights import Lamp, LampState

__all__ = [
    "ALL_DARK",
    "COMBINATIONS",
    "EXPLORATION_CODES",
    "Lamp",
    "LampState",
    "LightSpecLike",
    "code_of",
    "code_of_specs",
    "lamps_of",
    "name_of",
]


_BIT = {Lamp.GREEN: 1, Lamp.YELLOW: 2, Lamp.RED: 4}
ALL_DARK = 0
COMBINATIONS = tuple(range(8))  # every lit/dark combination of three lamps, by code
EXPLORATION_CODES = tuple(range(1, 8))  # the seven steady patterns of the 2016 exploration


def code_of(lit: Iterable[Lamp]) -> int:
    """The 3-bit code of a set of lit lamps (``{RED, GREEN}`` -> 5)."""
    code = 0
    for lamp in lit:
        code |= _BIT[lamp]
    return code


def lamps_of(code: int) -> frozenset[Lamp]:
    """The lit lamps of a code (5 -> ``{RED, GREEN}``)."""
    if not 0 <= code < 8:
        raise ValueError(f"a lamp code is 0..7, not {code}")
    return frozenset(lamp for lamp, bit in _BIT.items() if code & bit)


class LightSpecLike(Protocol):
    """What a ``llsf_msgs.LightSpec`` has (colour and state as the enums' numbers)."""

    @property
    def color(self) -> int: ...

    @property
    def state(self) -> int: ...


def code_of_specs(specs: Iterable[LightSpecLike] | Mapping[Lamp, LampState]) -> int:
    """The code of an exploration signal: the LightSpecs of an ``ExplorationSignal`` (or a
    lamp -> state map). Lamps not named are off.

    Raises ValueError for a BLINK state: the 2016 exploration codes are steady."""
    pairs: Iterable[tuple[int, int]] = (
        specs.items()
        if isinstance(specs, Mapping)
        else ((int(s.color), int(s.state)) for s in specs)
    )
    lit: list[Lamp] = []
    for color, state in pairs:
        st = LampState(int(state))
        if st is LampState.BLINK:
            raise ValueError("an exploration signal has steady lamps only")
        if st is LampState.ON:
            lit.append(Lamp(int(color)))
    return code_of(lit)


def name_of(code: int) -> str:
    """A short name of a code for logs and reports: ``R+Y``, ``G``; ``dark`` for 0."""
    lit = lamps_of(code)
    names = [
        c for lamp, c in ((Lamp.RED, "R"), (Lamp.YELLOW, "Y"), (Lamp.GREEN, "G")) if lamp in lit
    ]
    return "+".join(names) if names else "dark"
