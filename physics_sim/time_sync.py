"""When the simulator sends its clock (SimTimeSync) to the referee box. No I/O; wall time is
passed in.

Two limits, both on physics-step boundaries (a sync always carries a step's exact end time):

* ``sim_hz``: at most this many syncs per *simulated* second (the rate rounded to a divisor of
  the physics rate, so that the syncs do not drift against the steps' integer ns times).
* ``wall_hz``: at most this many syncs per *wall* second while the referee box does not
  acknowledge the syncs. A real 2016 refbox never does: it runs one CLIPS rule per message and
  samples the time on its 40 ms timer, so more than 25 per wall second only fill its TCP queue
  (at 125/s it fell from 5x to 1.8x). The emulator echoes every sync; then the acknowledgements
  pace the world (the hub never runs more than a step or two ahead of them), so the referee box
  cannot fall behind whatever the rate, and only ``sim_hz`` applies.

A machine event's step always gets its sync, so the referee box stamps the event with the time
it happened; events are a few per minute, so this does not flood.

Measured with the defaults (25 and 25; ``benchmarks/bench_time_sync.py``, no robots): without
acknowledgements 25.0 per wall second at 1x, at 10x and flat out; with the emulator's echo 30/s
at 1x (every 2nd 60 Hz step), 300/s at 10x, and flat out 3,900 to 6,800/s (world at 130x
to 225x; as fast as the emulator answers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class TimeSyncPolicy:
    sim_hz: float = 25.0  # per simulated second
    wall_hz: float = 25.0  # per wall second without acknowledgements; 0: no wall limit

    def __post_init__(self) -> None:
        if not self.sim_hz > 0 or self.wall_hz < 0 or math.isnan(self.wall_hz):
            raise ValueError("the sync rate per simulated second must be > 0, per wall s >= 0")


class TimeSyncSchedule:
    """Decides at each step boundary whether a sync goes out; see the module docstring."""

    def __init__(self, policy: TimeSyncPolicy, physics_rate_hz: int) -> None:
        self.policy = policy
        self.steps_per_sync = max(1, round(physics_rate_hz / policy.sim_hz))
        self._wall_period = 0.0 if policy.wall_hz == 0 else 1.0 / policy.wall_hz
        self._next_step = 0
        self._next_wall = -math.inf
        self.sent = 0

    def due(self, steps: int, now: float, acknowledged: bool) -> bool:
        """A regular sync may go out after step ``steps`` at wall time ``now``."""
        if steps < self._next_step:
            return False
        return acknowledged or now >= self._next_wall

    def record(self, steps: int, now: float) -> None:
        """A sync went out after step ``steps`` at wall time ``now`` (regular or forced)."""
        self.sent += 1
        self._next_step = steps + self.steps_per_sync
        if self._wall_period > 0:
            # Keep to the average rate when sends come late (a step boundary is rarely exactly
            # on time), but never bank more than one period: any window of W wall seconds
            # holds at most W * wall_hz + 2 regular syncs.
            late = now - self._next_wall
            base = self._next_wall if late < self._wall_period else now
            self._next_wall = base + self._wall_period
