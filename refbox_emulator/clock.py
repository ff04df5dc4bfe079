"""The clock the referee box runs on: the wall clock (optionally sped up), or the simulator's.

* Wall mode: refbox time is the Unix time at start plus the monotonic time since, times
  ``speed`` (so beacons carry wall-clock-like times, as the real refbox's do).
* Simulator: once a simulator sends SimTimeSync, the shell ticks the engine once per sync at the
  simulator's time, so a lockstep run is reproducible and a run N times faster plays the same
  game. With ``wait_for_simulator`` the clock stands at 0 until the first sync and then *is* the
  simulator's time; otherwise it switches over at the first sync with an offset that keeps it
  continuous (the engine's periodic sends and timeouts need a clock that never runs backwards).

No I/O; both clocks are injected.
"""

from __future__ import annotations

import time
from collections.abc import Callable


class RefboxClock:
    """Current refbox time in seconds; never runs backwards."""

    def __init__(
        self,
        speed: float = 1.0,
        *,
        wait_for_simulator: bool = False,
        monotonic: Callable[[], float] = time.monotonic,
        epoch: Callable[[], float] = time.time,
        max_sim_time: float = 1e6,
        max_time_jump: float = 60.0,
    ) -> None:
        if speed <= 0:
            raise ValueError(f"speed must be positive, got {speed}")
        if max_sim_time <= 0 or max_time_jump <= 0:
            raise ValueError("max_sim_time and max_time_jump must be positive")
        self.speed = speed
        self.max_sim_time = max_sim_time
        self.max_time_jump = max_time_jump
        self.wait_for_simulator = wait_for_simulator
        self.sim_driven = False
        self._monotonic = monotonic
        self._origin_wall = monotonic()
        self._origin_time = 0.0 if wait_for_simulator else epoch()
        self._offset = 0.0
        self._sim_now = 0.0

    def now(self) -> float:
        if self.sim_driven:
            return self._sim_now
        if self.wait_for_simulator:
            return self._origin_time
        return self._origin_time + (self._monotonic() - self._origin_wall) * self.speed

    def implausible(self, sec: int, nsec: int) -> str | None:
        """Why a simulator time from the network cannot be taken, or None if it can: out of
        the range a game can have, or a step forward larger than ``max_time_jump`` (float
        seconds near 2**62 cannot even count the wall clock's increments)."""
        if not 0 <= nsec < 1_000_000_000:
            return f"nsec {nsec} outside [0, 1e9)"
        if not 0 <= sec <= self.max_sim_time:
            return f"time {sec} s outside [0, {self.max_sim_time:g}] s"
        if self.sim_driven:
            step = (sec * 1_000_000_000 + nsec) / 1e9 + self._offset - self._sim_now
            if step > self.max_time_jump:
                return f"a jump of {step:.1f} s forward (at most {self.max_time_jump:g} s)"
        return None

    def follow_simulator(self, sim_time: float) -> bool:
        """Take the simulator's time; True if refbox time moved forward (the shell then ticks)."""
        if not self.sim_driven:
            current = self.now()
            self._offset = max(0.0, current - sim_time)
            self._sim_now = current
            self.sim_driven = True
        new = sim_time + self._offset
        if new <= self._sim_now:
            return False
        self._sim_now = new
        return True

    def release_simulator(self) -> None:
        """The simulator went away: continue on the wall clock from the last time."""
        if self.sim_driven:
            self._origin_time = self._sim_now
            self._origin_wall = self._monotonic()
            self.sim_driven = False
            self.wait_for_simulator = False
