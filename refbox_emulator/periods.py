"""Periodic sending (rules-2016.md section 3.4, wire-spec section 6).

Periods are minimum intervals checked on the 40 ms tick, so a real interval is the period
rounded up to the next tick. A burst makes the first N sends after a trigger use a shorter
period.
"""

from __future__ import annotations

from dataclasses import dataclass

_EPS = 1e-9  # float sums of 40 ms ticks must not miss a period by a rounding error


@dataclass(slots=True)
class Periodic:
    """When one periodic message is due. ``period`` None: sent only during bursts."""

    period: float | None
    burst_period: float = 0.0
    burst_left: int = 0
    last: float | None = None

    def burst(self, count: int) -> None:
        """The next ``count`` sends use the burst period (restarting any running burst)."""
        self.burst_left = count

    def restart(self, burst: int = 0) -> None:
        """Send at the next check, then follow the period (used when a phase starts)."""
        self.last = None
        self.burst_left = burst

    def due(self, now: float) -> bool:
        """True (and the send counted) if the message is to be sent at ``now``."""
        period = self.burst_period if self.burst_left > 0 else self.period
        if period is None:
            return False
        if self.last is not None and now - self.last < period - _EPS:
            return False
        self.last = now
        if self.burst_left > 0:
            self.burst_left -= 1
        return True
