"""Rule constants of a rules profile. Only "rcll2016" (referee box tag 2016-1) exists so far;
the 2025 rules are a later second profile.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class RulesProfile:
    name: str
    setup_duration: float = 300.0
    exploration_duration: float = 240.0
    production_duration: float = 900.0
    overtime_end: float = 1200.0
    robot_lost_timeout: float = 5.0
    robot_removed_timeout: float = 1080.0


RCLL2016 = RulesProfile(name="rcll2016")
_PROFILES = {RCLL2016.name: RCLL2016}


def profile(name: str) -> RulesProfile:
    try:
        return _PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown rules profile {name!r}; known: {', '.join(_PROFILES)}") from None
