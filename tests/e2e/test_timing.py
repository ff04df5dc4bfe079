"""The e2e time comparison itself: it flags what its clock mode does not allow."""

from __future__ import annotations

from tests.support.timing import STEP, TICK, allowed_earliness, allowed_lateness, compare_times

LOCK = [
    ("C-BS", "IDLE", "PREPARED", 171.0, "prepared"),
    ("C-BS", "PREPARED", "PROCESSING", 171.0, "dispense"),
    ("C-BS", "PROCESSED", "READY-AT-OUTPUT", 171.45, "workpiece at output"),
]


def shifted(robot_late: float, gap_error: float = 0.0) -> list[tuple[str, str, str, float, str]]:
    a, b, c = LOCK
    return [
        (*a[:3], a[3] + robot_late, a[4]),
        (*b[:3], b[3] + robot_late, b[4]),
        (*c[:3], c[3] + robot_late + gap_error, c[4]),
    ]


def test_a_robot_delay_within_the_lead_bound_and_equal_gaps_pass() -> None:
    assert compare_times(LOCK, shifted(allowed_lateness(6) - 1e-6), 6) == []
    assert compare_times(LOCK, shifted(-STEP), 6) == []  # a step early, as paced runs can be


def test_a_robot_delay_beyond_the_lead_bound_is_flagged() -> None:
    (problem,) = compare_times(LOCK, shifted(allowed_lateness(6) + 0.01), 6)
    assert "robot-caused" in problem


def test_an_early_robot_time_is_allowed_as_far_as_the_measured_refbox_lag() -> None:
    assert compare_times(LOCK, shifted(-allowed_earliness(0.0) + 1e-6), 6) == []
    (problem,) = compare_times(LOCK, shifted(-allowed_earliness(0.0) - 0.01), 6)
    assert "robot-caused" in problem
    assert compare_times(LOCK, shifted(-allowed_earliness(0.1) + 1e-6), 6, refbox_lag=0.1) == []
    assert compare_times(LOCK, shifted(-allowed_earliness(0.1) - 0.01), 6, refbox_lag=0.1) != []


def test_a_simulator_duration_that_differs_is_flagged() -> None:
    (problem,) = compare_times(LOCK, shifted(0.0, gap_error=TICK + 0.01), 6)
    assert "after the previous" in problem
