"""``llsf_msgs.Time`` {sec, nsec} <-> seconds and nanoseconds: the one place every process
converts the wire's time. No I/O.

Two readings in seconds, kept apart on purpose: :func:`seconds` (``sec + nsec * 1e-9``, what the
team layer has always used) and :func:`exact_seconds` (integer nanoseconds divided once: the
double nearest to the exact value; ``sec + nsec * 1e-9`` is off by an ulp for many times, e.g.
0.12 s, which matters where a clock must equal another process's clock to the bit).
"""

from __future__ import annotations

from wireformat.msgs.llsf_msgs import Time_pb2

NS_PER_S = 1_000_000_000


def seconds(t: Time_pb2.Time) -> float:
    """A Time in seconds (``sec + nsec * 1e-9``)."""
    return t.sec + t.nsec * 1e-9


def exact_seconds(t: Time_pb2.Time) -> float:
    """A Time in seconds, the double nearest to its exact value."""
    return time_ns(t) / 1e9


def time_ns(t: Time_pb2.Time) -> int:
    """A Time in integer nanoseconds."""
    return t.sec * NS_PER_S + t.nsec


def set_time(t: Time_pb2.Time, seconds: float) -> None:
    """Write ``seconds`` into ``t``, nanoseconds rounded to the nearest (and kept below 1 s)."""
    whole = int(seconds // 1)
    t.sec, t.nsec = whole, min(999_999_999, round((seconds - whole) * 1e9))


def set_time_ns(t: Time_pb2.Time, nanoseconds: int) -> None:
    """Write integer ``nanoseconds`` into ``t``."""
    t.sec, t.nsec = nanoseconds // NS_PER_S, nanoseconds % NS_PER_S
