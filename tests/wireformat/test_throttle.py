"""Rate-limited warnings: the first lines per peer in full, then a count every interval."""

from __future__ import annotations

from typing import Any

import pytest

from wireformat.transport.throttle import RateLimitedWarnings, by_host


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def make(
    burst: int = 5, interval: float = 5.0, max_peers: int = 1024
) -> tuple[RateLimitedWarnings, list[tuple[str, dict[str, Any]]], FakeClock]:
    lines: list[tuple[str, dict[str, Any]]] = []
    clock = FakeClock()
    warnings = RateLimitedWarnings(
        lambda e, f: lines.append((e, f)),
        burst=burst,
        interval=interval,
        max_peers=max_peers,
        clock=clock,
    )
    return warnings, lines, clock


def test_first_warnings_in_full_then_counted() -> None:
    warnings, lines, clock = make(burst=3, interval=5.0)
    for i in range(10):
        warnings.warn("a:1", "dropped frame", n=i)
    assert [f["n"] for _e, f in lines] == [0, 1, 2]
    clock.now = 2.5
    warnings.warn("a:1", "dropped frame", n=10)
    assert len(lines) == 3
    clock.now = 5.0
    warnings.warn("a:1", "dropped frame", n=11)
    assert lines[-1] == ("dropped frame (repeated)", {"peer": "a", "suppressed": 9, "n": 11})
    assert warnings.total == 12 and warnings.written == 4


def test_a_flood_of_100000_bad_frames_writes_a_bounded_number_of_lines() -> None:
    warnings, lines, clock = make(burst=5, interval=5.0)
    for i in range(100_000):
        clock.now = i * 1.2e-4  # 100,000 frames over 12 s
        warnings.warn("127.0.0.1:5555", "dropped frame", error="bad")
    warnings.flush()
    assert len(lines) == 5 + 2 + 1  # burst, a count after 5 and 10 s, the rest at flush
    assert sum(f.get("suppressed", 0) for _e, f in lines) + 5 == 100_000


def test_many_connections_of_one_host_are_one_peer() -> None:
    """A client that opens a new TCP connection (a new port) per bad frame gets no more lines."""
    warnings, lines, _clock = make(burst=5)
    for port in range(10_000, 20_000):
        warnings.warn(f"[::ffff:127.0.0.1]:{port}", "dropped frame")
    warnings.flush()
    assert len(lines) == 6
    assert lines[0][1]["peer"] == "[::ffff:127.0.0.1]:10000"  # full lines: the real peer
    assert lines[-1][1] == {"peer": "[::ffff:127.0.0.1]", "suppressed": 9_995}


@pytest.mark.parametrize(
    ("peer", "host"),
    [("1.2.3.4:5", "1.2.3.4"), ("[::1]:80", "[::1]"), ("::1", "::1"), ("tick", "tick"),
     ("robot 2", "robot 2"), ("a:b", "a:b")],
)  # fmt: skip
def test_by_host(peer: str, host: str) -> None:
    assert by_host(peer) == host


def test_peers_are_limited_separately() -> None:
    warnings, lines, _clock = make(burst=2)
    for _ in range(5):
        warnings.warn("a:1", "x")
        warnings.warn("b:2", "x")
    assert [f["peer"] for _e, f in lines] == ["a:1", "b:2", "a:1", "b:2"]


def test_a_quiet_peer_starts_afresh_and_its_count_is_written() -> None:
    warnings, lines, clock = make(burst=1, interval=5.0)
    warnings.warn("a:1", "x")
    warnings.warn("a:1", "x")  # suppressed
    clock.now = 4.999
    assert len(lines) == 1
    clock.now = 10.0
    warnings.warn("a:1", "x")
    assert lines[1] == ("x (repeated)", {"peer": "a", "suppressed": 1})
    assert lines[2] == ("x", {"peer": "a:1"})


def test_forgotten_peers_are_bounded_and_summarised() -> None:
    warnings, lines, _clock = make(burst=1, max_peers=2)
    warnings.warn("a:1", "x")
    warnings.warn("a:1", "x")  # suppressed, pending
    warnings.warn("b:1", "x")
    warnings.warn("c:1", "x")  # evicts a:1, whose count is written
    assert ("x (repeated)", {"peer": "a", "suppressed": 1}) in lines
    assert len(warnings._peers) == 2


def test_nonsense_settings_are_refused() -> None:
    with pytest.raises(ValueError):
        make(burst=0)
    with pytest.raises(ValueError):
        make(interval=0)
