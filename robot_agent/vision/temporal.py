"""ON / OFF / BLINK per lamp from per-frame lit/dark decisions with their timestamps.

One image shows whether each lamp emits light at that instant; a blinking lamp is lit in one
half of each blink period and dark in the other (the simulator: lit in the first half of
every period of ``blink_hz`` = 2 Hz by default, in simulated time). So a lamp is

* BLINK when, within the window, it was seen lit and seen dark at least ``min_each`` times;
* ON (OFF) when it was seen lit (dark) in all but fewer than ``min_each`` frames, **and** the
  frames cover the blink cycle: every arc of ``coverage`` of a period holds at least
  ``min_each`` frames, so that a blinking lamp could not have shown one state only;
* undecided (None) otherwise: the caller takes more images.

Sampling matters: frames at a multiple of the blink period (the simulator's default camera
rate of 2 Hz against 2 Hz blinking) all see the same phase, and a blinking lamp looks steady.
The coverage rule refuses to decide then; stream at 5 Hz (phases step by 0.4 of a period)
for a second or take single images at spread-out times.

I/O-free: feed frames with their (simulated) times, ask for the estimate.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from robot_agent.vision.classifier import LightFrame
from robot_agent.vision.patterns import EXPLORATION_CODES, Lamp, LampState, code_of

__all__ = ["LampStateFilter", "LightSignal", "phase_covered"]


def phase_covered(times: list[float], blink_hz: float, arc: float, min_each: int) -> bool:
    """Whether every arc of ``arc`` periods of the blink cycle holds ``min_each`` frames."""
    n = len(times)
    if n < 2 * min_each or min_each < 1:
        return False
    phases = sorted((t * blink_hz) % 1.0 for t in times)
    for i in range(n):
        j = i + min_each
        span = phases[j] - phases[i] if j < n else phases[j - n] + 1.0 - phases[i]
        if span >= arc:
            return False
    return True


@dataclass(frozen=True, slots=True)
class LightSignal:
    """The filter's estimate over its window."""

    lamps: dict[Lamp, LampState | None]  # None: undecided
    frames: int  # frames with a tower in the window
    lit_share: dict[Lamp, float]  # fraction of those frames in which each lamp was lit
    pattern_probabilities: tuple[float, ...]  # mean per-frame probabilities of codes 1..7

    @property
    def decided(self) -> bool:
        """Whether every lamp has a state."""
        return all(s is not None for s in self.lamps.values())

    @property
    def steady_code(self) -> int | None:
        """The exploration code 1..7 when every lamp is decided and none blinks."""
        if not self.decided or LampState.BLINK in self.lamps.values():
            return None
        code = code_of(lamp for lamp, s in self.lamps.items() if s is LampState.ON)
        return code if code in EXPLORATION_CODES else None


class LampStateFilter:
    """Sliding window of per-frame lamp decisions; see the module docstring."""

    def __init__(
        self,
        window: float = 2.0,
        blink_hz: float = 2.0,
        min_each: int = 2,
        coverage: float = 0.45,
    ) -> None:
        if window <= 0 or blink_hz <= 0 or min_each < 1 or not 0 < coverage <= 0.5:
            raise ValueError("window, blink_hz > 0; min_each >= 1; 0 < coverage <= 0.5")
        self.window = window
        self.blink_hz = blink_hz
        self.min_each = min_each
        self.coverage = coverage
        self._frames: deque[tuple[float, LightFrame]] = deque()

    def reset(self) -> None:
        """Forget every frame (the robot moved to another machine)."""
        self._frames.clear()

    def add(self, time: float, frame: LightFrame) -> None:
        """A classified image taken at ``time`` (seconds); frames without a tower are dropped."""
        if self._frames and time < self._frames[-1][0]:
            self.reset()  # time went backwards: a new clock or a restarted simulation
        if frame.found:
            self._frames.append((time, frame))
        self._forget(time)

    def _forget(self, now: float) -> None:
        while self._frames and self._frames[0][0] < now - self.window:
            self._frames.popleft()

    def estimate(self, now: float | None = None) -> LightSignal:
        """Per lamp ON/OFF/BLINK (None: undecided) over the frames in the window (ending at
        ``now`` if given, else at the last frame)."""
        if now is not None:
            self._forget(now)
        frames = [f for _, f in self._frames]
        times = [t for t, _ in self._frames]
        covered = phase_covered(times, self.blink_hz, self.coverage, self.min_each)
        lamps: dict[Lamp, LampState | None] = {}
        share: dict[Lamp, float] = {}
        for lamp in Lamp:
            lit = sum(1 for f in frames if f.lit_probability(lamp) > 0.5)
            dark = len(frames) - lit
            share[lamp] = lit / len(frames) if frames else math.nan
            if lit >= self.min_each and dark >= self.min_each:
                lamps[lamp] = LampState.BLINK
            elif covered:
                lamps[lamp] = LampState.ON if lit > dark else LampState.OFF
            else:
                lamps[lamp] = None
        if frames:
            mean = np.mean([f.pattern_probabilities() for f in frames], axis=0)
            probs = tuple(float(x) for x in mean)
        else:
            probs = (0.0,) * len(EXPLORATION_CODES)
        return LightSignal(lamps, len(frames), share, probs)
