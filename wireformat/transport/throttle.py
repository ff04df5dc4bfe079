"""Rate-limited warnings about bad input, per peer host.

A peer that sends garbage as fast as it can must not turn into as many log lines: each peer's
first ``burst`` warnings are written in full, then they are counted, and every ``interval``
seconds one line says how many were left out (with the last of them). A peer that stays quiet
for ``interval`` starts afresh. Peers are grouped by host (``group``, default
:func:`by_host`): a client that opens thousands of short TCP connections, each from a new port,
is still one peer, so the log stays bounded however many connections it makes. No I/O: the
log call and the clock are injected.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

#: ``emit(event, fields)``: writes one log line.
Emit = Callable[[str, dict[str, Any]], None]


def by_host(peer: str) -> str:
    """``host`` of ``host:port`` or ``[host]:port`` (anything else as it is)."""
    host, sep, port = peer.rpartition(":")
    if not sep or not port.isdigit() or (":" in host and not host.startswith("[")):
        return peer
    return host


@dataclass
class _PeerState:
    in_burst: int = 0
    suppressed: int = 0
    window_start: float = 0.0
    last_seen: float = 0.0
    last_fields: dict[str, Any] = field(default_factory=dict)
    last_event: str = ""


class RateLimitedWarnings:
    """Per-peer rate limiting of warning lines (see the module docstring)."""

    def __init__(
        self,
        emit: Emit,
        *,
        burst: int = 5,
        interval: float = 5.0,
        max_peers: int = 1024,
        clock: Callable[[], float] = time.monotonic,
        group: Callable[[str], str] = by_host,
    ) -> None:
        if burst < 1 or interval <= 0 or max_peers < 1:
            raise ValueError("burst and max_peers must be >= 1 and interval > 0")
        self._emit = emit
        self.burst = burst
        self.interval = interval
        self.max_peers = max_peers
        self._clock = clock
        self._group = group
        self._peers: OrderedDict[str, _PeerState] = OrderedDict()
        self.total = 0  # every warning asked for, written or not
        self.written = 0  # lines actually written (full ones and summaries)

    def warn(self, peer: str, event: str, **fields: Any) -> None:
        """One warning about ``peer``; written, or counted for the next summary (of its group)."""
        now = self._clock()
        self.total += 1
        written_as = peer
        peer = self._group(peer)
        state = self._peers.get(peer)
        if state is None or now - state.last_seen >= self.interval:
            if state is not None:
                self._summarise(peer, state)
            state = _PeerState(window_start=now)
            self._peers[peer] = state
            self._evict()
        self._peers.move_to_end(peer)
        state.last_seen = now
        if state.in_burst < self.burst:
            state.in_burst += 1
            self._write(event, {"peer": written_as, **fields})
            if state.in_burst == self.burst:
                state.window_start = now
            return
        state.suppressed += 1
        state.last_event, state.last_fields = event, fields
        if now - state.window_start >= self.interval:
            self._summarise(peer, state)
            state.window_start = now

    def flush(self) -> None:
        """Write the pending counts of every peer (at shutdown)."""
        for peer, state in self._peers.items():
            self._summarise(peer, state)

    def _summarise(self, peer: str, state: _PeerState) -> None:
        if state.suppressed:
            self._write(
                f"{state.last_event} (repeated)",
                {"peer": peer, "suppressed": state.suppressed, **state.last_fields},
            )
            state.suppressed = 0

    def _evict(self) -> None:
        while len(self._peers) > self.max_peers:
            peer, state = self._peers.popitem(last=False)
            self._summarise(peer, state)

    def _write(self, event: str, fields: dict[str, Any]) -> None:
        self.written += 1
        self._emit(event, fields)
