"""The teamserver's time: the referee box's game time, made continuous across phases.

The referee box's GameState carries its game time once a second, reset on entering EXPLORATION
and PRODUCTION only. :class:`MatchClock` turns that into one monotonic clock: it advances by the
game time that passed between GameStates (those two phases add their own time from their start),
and between GameStates it extrapolates with the wall clock at the observed rate of game time per
wall second, never by more than ``max_extrapolation`` game seconds. A paused game stops the
clock. Everything that decides on time (robot timeouts, re-sends, schedulers) reads this clock,
so the teamserver plays the same at any simulation speed. The clock starts at 0 with the first
GameState it sees, or, for a teamserver resuming a match from its store, where that match's
clock stood at its last stored GameState (:meth:`MatchClock.resume`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from wireformat.msgs.llsf_msgs import GameState_pb2

RESETTING_PHASES = (GameState_pb2.GameState.EXPLORATION, GameState_pb2.GameState.PRODUCTION)

RATE_WINDOW = 2.0
"""Wall seconds over which the speed of game time is measured."""


class MatchClock:
    def __init__(
        self,
        wall: Callable[[], float] = time.monotonic,
        rate: float = 1.0,
        max_extrapolation: float = 2.0,
    ) -> None:
        self._wall = wall
        self.rate = rate
        self.max_extrapolation = max_extrapolation
        self._base = 0.0
        self._phase: int | None = None
        self._phase_time = 0.0
        self._running = False
        self._at_wall = wall()
        self._last = 0.0
        self._ref: tuple[float, float] | None = None  # (wall, base) where the rate is measured from

    def resume(self, phase: int, phase_time: float, base: float) -> None:
        """Go on from a clock that stood at ``base`` when the referee box said ``phase_time``
        in ``phase`` (a restarted teamserver: the next GameState advances it from there)."""
        self._phase, self._phase_time = phase, phase_time
        self._base = self._last = base

    def update(self, phase: int, phase_time: float, running: bool) -> float:
        """A GameState arrived; returns the clock's time."""
        wall = self._wall()
        if self._phase is not None:
            # Only entering EXPLORATION or PRODUCTION resets the game time (rules-2016 4.2);
            # POST_GAME, for one, goes on from the production time.
            resets = phase != self._phase and phase in RESETTING_PHASES
            advance = phase_time if resets else phase_time - self._phase_time
            if advance > 0:
                self._base += advance
        if running and self._running and self._ref is not None:
            ref_wall, ref_base = self._ref
            if wall - ref_wall >= RATE_WINDOW:  # learn the speed over a window of wall time
                observed = (self._base - ref_base) / (wall - ref_wall)
                self.rate = min(100.0, max(0.05, observed))
                self._ref = (wall, self._base)
        else:
            self._ref = (wall, self._base) if running else None
        self._phase, self._phase_time, self._running = phase, phase_time, running
        self._at_wall = wall
        return self.now()

    def now(self) -> float:
        extra = 0.0
        if self._running:
            extra = min(self.max_extrapolation, (self._wall() - self._at_wall) * self.rate)
        self._last = max(self._last, self._base + extra)
        return self._last
