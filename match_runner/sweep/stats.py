"""Box-plot figures as the thesis draws them (section 7.2): the median, the upper and lower
quartile, outliers "as far away from the median as 1.5 times the difference between the upper
and lower quartile", and whiskers spanning the values that are not outliers.

Decisions where the thesis is silent: quartiles are numpy's default (linear interpolation
between order statistics); a value is an outlier when it lies strictly further than 1.5 IQR
from the median; runs without a value (acc_Z when nothing was reported) are left out.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

OUTLIER_IQR = 1.5


@dataclass(frozen=True)
class BoxStats:
    """The figures of one box."""

    count: int
    median: float
    q1: float
    q3: float
    low: float  # the lower whisker: the smallest value that is not an outlier
    high: float
    outliers: tuple[float, ...]
    mean: float

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1


def is_outlier(value: float, median: float, iqr: float) -> bool:
    """The thesis's rule: further than 1.5 IQR from the median (not from the quartiles)."""
    return abs(value - median) > OUTLIER_IQR * iqr


def box_stats(values: Sequence[float | None]) -> BoxStats | None:
    """The box of ``values`` (None left out); None when no value is left."""
    data = np.array([v for v in values if v is not None], dtype=float)
    if data.size == 0:
        return None
    q1, median, q3 = (float(q) for q in np.percentile(data, [25, 50, 75]))
    kept = [float(v) for v in data if not is_outlier(float(v), median, q3 - q1)]
    out = tuple(float(v) for v in data if is_outlier(float(v), median, q3 - q1))
    return BoxStats(
        count=int(data.size),
        median=median,
        q1=q1,
        q3=q3,
        low=min(kept),
        high=max(kept),
        outliers=out,
        mean=float(data.mean()),
    )
