"""A lidar scan as the robot link delivers it (``SimSensorFrame.ranges_f32le`` with the beam
geometry of ``SimRobotWelcome``): beam i points at ``angle_min + i * increment`` in the robot
frame (x forward, y left, angles counter-clockwise), +inf where nothing was hit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class LaserScan:
    """Ranges of one scan and the scanner's fixed geometry."""

    ranges: FloatArray
    angle_min: float
    increment: float
    range_min: float = 0.05
    range_max: float = 5.6

    @staticmethod
    def from_bytes(
        data: bytes, angle_min: float, increment: float, range_min: float, range_max: float
    ) -> LaserScan:
        """A scan from the link's little-endian float32 ranges."""
        ranges = np.frombuffer(data, dtype="<f4").astype(np.float64)
        return LaserScan(ranges, angle_min, increment, range_min, range_max)

    @property
    def beams(self) -> int:
        return int(self.ranges.shape[0])

    @property
    def full_circle(self) -> bool:
        return self.beams * self.increment >= 2 * math.pi - 1e-6

    def angles(self) -> FloatArray:
        return self.angle_min + np.arange(self.beams, dtype=np.float64) * self.increment

    def valid(self) -> npt.NDArray[np.bool_]:
        """Beams with a usable return (finite and within the scanner's range)."""
        r = self.ranges
        with np.errstate(invalid="ignore"):
            return np.isfinite(r) & (r >= self.range_min) & (r <= self.range_max)

    def index_of(self, angle: float) -> int:
        """The beam nearest to a direction in the robot frame (clamped for a partial scan)."""
        k = round((angle - self.angle_min) / self.increment)
        if self.full_circle:
            return k % self.beams
        return min(max(k, 0), self.beams - 1)

    def point(self, index: int) -> tuple[float, float]:
        """The reflection of one beam in the robot frame (calc_coordinates of Algorithm 1)."""
        a = self.angle_min + index * self.increment
        r = float(self.ranges[index])
        return r * math.cos(a), r * math.sin(a)

    def points(self) -> FloatArray:
        """(N, 2) reflections of the valid beams in the robot frame."""
        ok = self.valid()
        a = self.angles()[ok]
        r = self.ranges[ok]
        return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
