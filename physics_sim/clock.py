"""Simulated time and sensor schedules, in integer nanoseconds so that nothing drifts.

The world advances by whole physics steps; step k ends at ``k * 10**9 // rate`` ns exactly.
A :class:`RateSchedule` fires a sensor at a rate in simulated time, independent of wall time.
"""

from __future__ import annotations

NS_PER_S = 1_000_000_000


class SimClock:
    """Counts physics steps; the simulated time is derived, never accumulated."""

    def __init__(self, rate_hz: int) -> None:
        if rate_hz <= 0:
            raise ValueError("the physics rate must be positive")
        self.rate_hz = rate_hz
        self.dt = 1.0 / rate_hz
        self.steps = 0

    @property
    def time_ns(self) -> int:
        return self.steps * NS_PER_S // self.rate_hz

    @property
    def time(self) -> float:
        """Simulated seconds since the world started."""
        return self.time_ns / NS_PER_S

    def advance(self) -> int:
        """One step on; returns the new time in ns."""
        self.steps += 1
        return self.time_ns

    def step_at(self, time_ns: int) -> int:
        """The first step that ends at or after ``time_ns`` (the step itself for its own end
        time, as a SimTimeSync carries it)."""
        return -(-time_ns * self.rate_hz // NS_PER_S)

    def steps_for(self, seconds: float) -> int:
        """Whole steps that cover ``seconds`` (at least one for any positive duration)."""
        return max(1, round(seconds * self.rate_hz)) if seconds > 0 else 0


class RateSchedule:
    """Fires at ``rate_hz`` in simulated time, first at ``start_ns``.

    When a step is longer than the period the schedule fires once and skips ahead, as a real
    sensor driver would drop frames rather than burst.
    """

    def __init__(self, rate_hz: float, start_ns: int) -> None:
        self.set_rate(rate_hz)
        self.next_ns = start_ns

    def set_rate(self, rate_hz: float) -> None:
        if rate_hz <= 0:
            raise ValueError("a sensor rate must be positive")
        self.period_ns = max(1, round(NS_PER_S / rate_hz))

    def due(self, now_ns: int) -> bool:
        """True (once) when the schedule fires at ``now_ns``."""
        if now_ns < self.next_ns:
            return False
        self.next_ns += self.period_ns
        if self.next_ns <= now_ns:
            self.next_ns = now_ns + self.period_ns
        return True
