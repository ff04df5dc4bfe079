"""The teamserver's time: the referee box's game time, made continuous across phases.

The referee box's GameState carries its game time once a second, reset on entering EXPLORATION and
PRODUCTION only. :class:`MatchClock` turns that into one monotonic clock: it advances by the game
time that passed between GameStates (those two phases add their own time from their start), and
between GameStates it extrapolates with the wall clock at the observed rate of game time per wall
second. A paused game stops the clock.

How far it extrapolates is learned too: the emulator sends GameState once per *game* second, the
real 2016-1 refbox once per *wall* second whatever the game speed (9 game seconds apart in a
lockstep match at 9x). The clock measures the wall time between GameStates and extrapolates up to
1.5 times the game time one such period holds (at least ``max_extrapolation``), so that it runs on
between a real refbox's GameStates instead of standing still and jumping. What it could not foresee
(the game sped up) still comes as a jump at the next GameState: :attr:`last_update` tells where the
clock stood after the GameState before (``since``), what it showed just before this one (``shown``)
and where it stands now (``now``); what happened between the two GameStates happened over
``since``..``now``, not ``since``..``shown`` (the dispatcher re-stamps the beacons of that time, so
that a robot that beaconed just before the jump is not taken for silent). Everything that decides on
time (robot timeouts, re-sends, schedulers) reads this clock, so the teamserver plays the same at
any simulation speed. The clock starts at 0 with the first GameState it sees, or, for a teamserver
resuming a match from its store, where that match's clock stood at its last stored GameState
(:meth:`MatchClock.resume`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from wireformat.msgs.llsf_msgs import GameState_pb2

RESETTING_PHASES = (GameState_pb2.GameState.EXPLORATION, GameState_pb2.GameState.PRODUCTION)

RATE_WINDOW = 2.0
"""Wall seconds over which the speed of game time is measured."""

PERIOD_MARGIN = 1.5
"""Extrapolate up to this many GameState periods' worth of game time."""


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
        self.period: float | None = None  # wall s between GameStates of a running game
        self.last_update = (0.0, 0.0, 0.0)  # (since, shown, now) of the latest GameState
        self._since = 0.0  # the clock's time right after the latest update

    def resume(self, phase: int, phase_time: float, base: float) -> None:
        """Go on from a clock that stood at ``base`` when the referee box said ``phase_time``
        in ``phase`` (a restarted teamserver: the next GameState advances it from there)."""
        self._phase, self._phase_time = phase, phase_time
        self._base = self._last = base

    def update(self, phase: int, phase_time: float, running: bool) -> float:
        """A GameState arrived; returns the clock's time."""
        wall = self._wall()
        shown = self._reading()
        if running and self._running:
            interval = wall - self._at_wall
            self.period = interval if self.period is None else 0.7 * self.period + 0.3 * interval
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
        now = self.now()
        self.last_update = (self._since, shown, now)
        self._since = now
        return now

    @property
    def extrapolation(self) -> float:
        """Game seconds the clock may run on beyond the latest GameState (module docstring);
        0 stays 0 (the clock moves only with GameState)."""
        if self.max_extrapolation == 0 or self.period is None:
            return self.max_extrapolation
        return max(self.max_extrapolation, PERIOD_MARGIN * self.rate * self.period)

    def now(self) -> float:
        self._last = self._reading()
        return self._last

    def _reading(self) -> float:
        """What :meth:`now` would show, without moving the clock's floor."""
        extra = 0.0
        if self._running:
            extra = min(self.extrapolation, (self._wall() - self._at_wall) * self.rate)
        return max(self._last, self._base + extra)
