"""The team core's record in memory: the events in a list, durable when the test says so.

:class:`MemoryRecord` is a :class:`~teamserver.events.MatchRecord` without a database, for the
core's tests (and anything that wants to watch the core): it keeps every event in order, and an
:data:`~teamserver.events.Acknowledged` event becomes durable only at :meth:`MemoryRecord.commit`
(or refused at :meth:`MemoryRecord.refuse`), as a row of the SQL store does at its commit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from teamserver import events as ev

E = TypeVar("E")


class MemoryRecord:
    """Every event the core recorded, in order."""

    def __init__(self) -> None:
        self.events: list[ev.MatchEvent] = []
        self._pending: list[ev.Acknowledged] = []
        self._settled: list[ev.Settled] = []

    def record(self, event: ev.MatchEvent) -> None:
        self.events.append(event)
        if isinstance(event, ev.ObservationAccepted | ev.ResultAccepted):
            self._pending.append(event)

    def settled(self) -> list[ev.Settled]:
        settled, self._settled = self._settled, []
        return settled

    def commit(self) -> None:
        """Everything recorded so far is durable."""
        self._settled += [ev.Settled(event) for event in self._pending]
        self._pending = []

    def refuse(self, why: str, which: Callable[[ev.Acknowledged], bool] = lambda e: True) -> None:
        """The pending events ``which`` selects are refused, for reason ``why``."""
        refused = [event for event in self._pending if which(event)]
        self._pending = [event for event in self._pending if not which(event)]
        self._settled += [ev.Settled(event, why) for event in refused]

    def of(self, kind: type[E]) -> list[E]:
        """The recorded events of one kind, in order."""
        return [event for event in self.events if isinstance(event, kind)]
