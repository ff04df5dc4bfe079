"""The core of a "read the light signal" skill: images in, a verdict out, time injected.

I/O-free, in the style of the project's protocol cores: the skill's asyncio layer sets the
camera to :data:`CAMERA_RATE_HZ` (``SimCameraConfig``), feeds every ``SimCameraImage`` with its
``sim_time``, and asks :meth:`LightReader.verdict` with the current time until it returns
something. The reader gives up at ``timeout``: with no tower seen (NO_TOWER) or with lamps
still undecided (UNDECIDED, e.g. images all at the same blink phase).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from robot_agent.vision.classifier import LightClassifier, LightFrame
from robot_agent.vision.temporal import LampStateFilter, LightSignal

__all__ = ["CAMERA_RATE_HZ", "LightReader", "LightVerdict", "ReadOutcome"]

# 5 Hz against 2 Hz blinking steps the phase by 0.4 of a period: 5 distinct phases per second.
CAMERA_RATE_HZ = 5.0


class ReadOutcome(enum.Enum):
    """How a reading ended."""

    DECIDED = "decided"
    NO_TOWER = "no tower"
    UNDECIDED = "undecided"


@dataclass(frozen=True, slots=True)
class LightVerdict:
    """The reading's result; ``signal`` holds the lamps and the pattern probabilities."""

    outcome: ReadOutcome
    signal: LightSignal
    images: int  # images fed
    started: float
    ended: float


class LightReader:
    """Reads one machine's light signal from a stream of camera images."""

    def __init__(
        self,
        classifier: LightClassifier,
        now: float,
        timeout: float = 3.0,
        min_duration: float = 1.0,
        blink_hz: float = 2.0,
    ) -> None:
        self._classifier = classifier
        self._filter = LampStateFilter(window=max(2.0, min_duration), blink_hz=blink_hz)
        self.started = now
        self.timeout = timeout
        self.min_duration = min_duration  # look this long even when decided earlier
        self._images = 0

    def feed(self, time: float, image: npt.NDArray[np.uint8] | bytes) -> None:
        """One camera image (decoded BGR or the link's JPEG/PNG bytes) taken at ``time``.

        Raises ValueError for bytes that do not decode; the caller logs and goes on."""
        if isinstance(image, bytes):
            frame = self._classifier.classify_encoded(image)
        else:
            frame = self._classifier.classify(image)
        self.add_frame(time, frame)

    def add_frame(self, time: float, frame: LightFrame) -> None:
        """An image classified elsewhere (e.g. in a worker thread, off the event loop)."""
        self._images += 1
        self._filter.add(time, frame)

    def verdict(self, now: float) -> LightVerdict | None:
        """The result once lamps are decided (after ``min_duration``) or at the timeout;
        None while still reading."""
        signal = self._filter.estimate(now)
        elapsed = now - self.started
        if signal.decided and elapsed >= self.min_duration:
            return LightVerdict(ReadOutcome.DECIDED, signal, self._images, self.started, now)
        if elapsed < self.timeout:
            return None
        outcome = ReadOutcome.NO_TOWER if signal.frames == 0 else ReadOutcome.UNDECIDED
        return LightVerdict(outcome, signal, self._images, self.started, now)
