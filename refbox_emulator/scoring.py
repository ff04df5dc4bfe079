"""Point events and the score (rules-2016.md section 3.3).

Every award is a point event. A team's score is the sum over phases of each phase's total
floored at 0. Faithful quirk: two events equal in (team, phase, game time, points, reason)
are one CLIPS fact in the refbox and count once (``collapse_identical_events``).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from field_model import Team
from refbox_emulator.game_state import Phase


@dataclass(frozen=True, slots=True)
class Award:
    """Points a rule module grants to a team; the engine stamps phase and game time on it."""

    team: Team
    points: int
    reason: str


@dataclass(frozen=True, slots=True)
class PointEvent:
    """One award: ``points`` (may be 0 or negative) for ``team`` in ``phase`` at ``game_time``."""

    team: Team
    phase: Phase
    game_time: float
    points: int
    reason: str


class Scoreboard:
    """The list of point events and the floored per-phase score derived from it."""

    def __init__(self, collapse_identical_events: bool = True) -> None:
        self._collapse = collapse_identical_events
        self._events: list[PointEvent] = []
        self._seen: set[PointEvent] = set()
        self._totals: dict[Team, dict[Phase, int]] = {team: defaultdict(int) for team in Team}

    @property
    def events(self) -> tuple[PointEvent, ...]:
        """Every counted event in award order (collapsed duplicates are not listed)."""
        return tuple(self._events)

    def award(self, event: PointEvent) -> bool:
        """Record an event; False if it collapsed into an identical earlier one."""
        if self._collapse:
            if event in self._seen:
                return False
            self._seen.add(event)
        self._events.append(event)
        self._totals[event.team][event.phase] += event.points
        return True

    def phase_totals(self, team: Team) -> dict[Phase, int]:
        """Unfloored sum of a team's events per phase."""
        return dict(self._totals[team])

    def score(self, team: Team) -> int:
        """The team's score: each phase's sum floored at 0, then summed."""
        return sum(max(0, total) for total in self._totals[team].values())
