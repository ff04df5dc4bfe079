"""Rate-limited warnings: the first lines per peer in full, then a count every interval."""

from __future__ import annotations

from typing import Any

import pytest

from wireformat.transport.throttle import RateLimitedWarnings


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
    assert lines[-1] == ("dropped frame (repeated)", {"peer": "a:1", "suppressed": 9, "n": 11})
    assert warnings.total == 12 and warnings.written == 4


def test_a_flood_of_100000_bad_frames_writes_a_bounded_number_of_lines() -> None:
    warnings, lines, clock = make(burst=5, interval=5.0)
    for i in range(100_000):
        clock.now = i * 1.2e-4  # 100,000 frames over 12 s
        warnings.warn("127.0.0.1:5555", "dropped frame", error="bad")
    warnings.flush()
    assert len(lines) == 5 + 2 + 1  # burst, a count after 5 and 10 s, the rest at flush
    assert sum(f.get("suppressed", 0) for _e, f in lines) + 5 == 100_000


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
    assert lines[1] == ("x (repeated)", {"peer": "a:1", "suppressed": 1})
    assert lines[2] == ("x", {"peer": "a:1"})


def test_forgotten_peers_are_bounded_and_summarised() -> None:
    warnings, lines, _clock = make(burst=1, max_peers=2)
    warnings.warn("a:1", "x")
    warnings.warn("a:1", "x")  # suppressed, pending
    warnings.warn("b:1", "x")
    warnings.warn("c:1", "x")  # evicts a:1, whose count is written
    assert ("x (repeated)", {"peer": "a:1", "suppressed": 1}) in lines
    assert len(warnings._peers) == 2


def test_nonsense_settings_are_refused() -> None:
    with pytest.raises(ValueError):
        make(burst=0)
    with pytest.raises(ValueError):
        make(interval=0)
