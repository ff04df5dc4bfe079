"""llsf_msgs.Time <-> seconds and nanoseconds."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from wireformat.msgs.llsf_msgs import Time_pb2
from wireformat.timestamps import exact_seconds, seconds, set_time, set_time_ns, time_ns


def test_seconds_and_exact_seconds() -> None:
    t = Time_pb2.Time(sec=0, nsec=120_000_000)
    assert seconds(t) == 0.12000000000000001  # sec + nsec * 1e-9, as the team layer reads it
    assert exact_seconds(t) == 0.12
    assert time_ns(Time_pb2.Time(sec=3, nsec=5)) == 3_000_000_005


def test_set_time_rounds_to_the_nanosecond_below_a_whole_second() -> None:
    t = Time_pb2.Time()
    set_time(t, 12.5)
    assert (t.sec, t.nsec) == (12, 500_000_000)
    set_time(t, 1.9999999999)
    assert (t.sec, t.nsec) == (1, 999_999_999)


@given(st.integers(min_value=0, max_value=2**40))
def test_nanoseconds_round_trip(ns: int) -> None:
    t = Time_pb2.Time()
    set_time_ns(t, ns)
    assert 0 <= t.nsec < 1_000_000_000 and time_ns(t) == ns
