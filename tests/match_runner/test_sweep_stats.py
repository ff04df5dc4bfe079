"""The thesis's box-plot figures: outliers measured from the median, whiskers over the rest."""

from __future__ import annotations

import pytest

from match_runner.sweep.stats import box_stats, is_outlier


def test_outliers_are_measured_from_the_median_not_from_the_quartiles() -> None:
    # quartiles 2 and 4, median 3, IQR 2: the thesis's fences are 3 -/+ 3 = 0 and 6; the usual
    # rule (quartiles -/+ 1.5 IQR) would put them at -1 and 7
    values = [-0.5, 2, 2, 2, 3, 4, 4, 4, 6.5]
    s = box_stats(values)
    assert s is not None
    assert (s.q1, s.median, s.q3) == (2.0, 3.0, 4.0)
    assert s.outliers == (-0.5, 6.5)  # both within the usual fences
    assert (s.low, s.high) == (2.0, 4.0)
    assert s.count == 9 and s.mean == pytest.approx(sum(values) / 9)


def test_a_value_exactly_at_the_fence_is_not_an_outlier() -> None:
    assert not is_outlier(6.0, 3.0, 2.0)
    assert is_outlier(6.01, 3.0, 2.0) and is_outlier(-0.01, 3.0, 2.0)


def test_with_no_spread_every_other_value_is_an_outlier() -> None:
    s = box_stats([6, 6, 6, 6, 5])
    assert s is not None and s.iqr == 0 and s.outliers == (5.0,) and s.low == s.high == 6.0


def test_missing_values_are_left_out_and_none_left_means_no_box() -> None:
    s = box_stats([None, 1.0, None, 0.5])
    assert s is not None and s.count == 2 and s.median == 0.75
    assert box_stats([None, None]) is None and box_stats([]) is None
