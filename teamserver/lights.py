"""Lamp patterns of the signal towers and the ExplorationInfo pairing of pattern and type string.

A report's ``type`` is not the machine type: it is the 8-character string that ExplorationInfo
pairs with the light pattern a machine shows (rules-2016.md section 4.1). A pattern is three lamp
states, red, yellow and green, each OFF, ON or BLINK (values equal ``llsf_msgs.LightState``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import NamedTuple

from field_model.lights import LampState as LampState


class LampPattern(NamedTuple):
    """The three lamps of a signal tower, top (red) to bottom (green)."""

    red: LampState
    yellow: LampState
    green: LampState

    @property
    def steady(self) -> bool:
        """No lamp blinks (exploration signals are steady; a blinking tower was reported)."""
        return LampState.BLINK not in self

    def short(self) -> str:
        """``R-G`` style: the letters of the lamps that are on (``*`` after a blinking one)."""
        marks = {LampState.OFF: "", LampState.ON: "", LampState.BLINK: "*"}
        parts = [
            f"{letter}{marks[state]}"
            for letter, state in zip("RYG", self, strict=True)
            if state is not LampState.OFF
        ]
        return "+".join(parts) or "off"

    @staticmethod
    def of(red: int, yellow: int, green: int) -> LampPattern:
        return LampPattern(LampState(red), LampState(yellow), LampState(green))


_COLOR_INDEX = {0: 0, 1: 1, 2: 2}  # llsf_msgs.LightColor RED 0, YELLOW 1, GREEN 2


def pattern_of_lights(lights: Iterable[tuple[int, int]]) -> LampPattern:
    """The pattern of a list of (LightColor, LightState) pairs; lamps not listed are OFF."""
    states = [LampState.OFF] * 3
    for color, state in lights:
        if color in _COLOR_INDEX:
            states[_COLOR_INDEX[color]] = LampState(state)
    return LampPattern(*states)


def type_of_pattern(signals: Mapping[str, LampPattern], pattern: LampPattern) -> str | None:
    """The type string ExplorationInfo pairs with ``pattern`` (None: no steady signal matches)."""
    if not pattern.steady:
        return None
    matches = [type_string for type_string, shown in signals.items() if shown == pattern]
    return matches[0] if len(matches) == 1 else None
