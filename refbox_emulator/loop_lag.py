"""How late the service's event loop runs: the worst lateness of a periodic wake-up.

A message that arrives while the loop is stalled (the process waits for a core, or works off a
backlog) waits as long as the stall. Following a paced simulator, that is how far the referee
box's clock may lag the simulator's: a robot's prepare read before the simulator's newest
SimTimeSync is stamped with an older time. The emulator measures it and writes it into its
report, so that a check of paced times can take it from the same run instead of assuming an
idle machine.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable


class LoopLag:
    """``await run()`` wakes every ``period`` wall seconds and keeps the worst lateness."""

    def __init__(self, period: float = 0.02, monotonic: Callable[[], float] = time.monotonic):
        if period <= 0:
            raise ValueError(f"period must be positive, got {period}")
        self.period = period
        self.worst = 0.0
        self._monotonic = monotonic

    def woke(self, planned: float, now: float) -> None:
        """A wake-up planned for ``planned`` came at ``now``."""
        self.worst = max(self.worst, now - planned)

    @property
    def bound(self) -> float:
        """Wall seconds a message may have waited at most: a stall that began just after a
        wake-up shows as lateness one period shorter than it was."""
        return self.worst + self.period

    async def run(self) -> None:
        while True:
            planned = self._monotonic() + self.period
            await asyncio.sleep(self.period)
            self.woke(planned, self._monotonic())
