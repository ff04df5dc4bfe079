"""The store's face to the service: open (migrate), pick the match, record events, load a match.

:class:`Store` is the team core's :class:`~teamserver.events.MatchRecord` on SQL: each event's
rows (:func:`~teamserver.store.rows.rows_of`) are only queued
(:class:`~teamserver.store.writer.StoreWriter`); the decision path never waits for the database.
:meth:`Store.load` reads what a restarted teamserver needs to resume: the observations in intake
order, the reports and tasks sent.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import structlog
from sqlalchemy import func, insert, select
from sqlalchemy.ext.asyncio import AsyncEngine

from teamserver import events as ev
from teamserver.store import models as m
from teamserver.store.engine import make_engine
from teamserver.store.resume import Snapshot, load_snapshot
from teamserver.store.rows import rows_of
from teamserver.store.schema import upgrade
from teamserver.store.writer import StoreWriter, Write

Clock = Callable[[], float]
log = structlog.get_logger("teamserver.store")
_ACKNOWLEDGED = (ev.ObservationAccepted, ev.ResultAccepted)
BUSY_WAIT = 0.25  # wall seconds one SQLite statement waits for a file another program holds


@dataclass(frozen=True, slots=True)
class MatchInfo:
    id: int
    name: str
    resumed: bool


class Store:
    """One store (SQLite file or PostgreSQL database) holding many matches."""

    def __init__(
        self, url: str, wall_clock: Clock = time.time, max_batch: int = 5000, give_up: float = 30.0
    ) -> None:
        self.url = url
        # a locked SQLite file is retried by the writer (for up to give_up); each single wait is
        # short, since a shutdown has to wait for the one under way (SIGINT: exit within 2 s)
        self.engine: AsyncEngine = make_engine(url, busy_timeout=min(BUSY_WAIT, give_up))
        self.writer = StoreWriter(self.engine, max_batch=max_batch, give_up=give_up)
        self.wall_clock = wall_clock
        self.match_id = 0
        self._settled: list[ev.Settled] = []
        self.writer.on_settled = self._settle

    async def open(self) -> None:
        """Migrate the schema to the latest version and start the writer."""
        await upgrade(self.engine)
        self.writer.start()

    async def close(self, timeout: float = 1.0) -> None:
        """Commit what is queued and close the database, each waiting at most ``timeout``
        seconds (a shutdown must not hang on a database that does not answer)."""
        await self.writer.close(timeout)
        try:
            await asyncio.wait_for(self.engine.dispose(), timeout)
        except TimeoutError:
            log.error("store not closed: the database does not answer")

    async def flush(self) -> None:
        await self.writer.flush()

    # -- matches ---------------------------------------------------------------------------
    async def begin_match(
        self,
        name: str,
        team_color: int,
        team_name: str,
        scheduler: str,
        parameters: Mapping[str, Any],
        resume: bool = True,
        resume_window: float = 900.0,
    ) -> MatchInfo:
        """Resume the latest unfinished match of this name and team that was active within
        ``resume_window`` wall seconds, or start a new one."""
        now = self.wall_clock()
        async with self.engine.begin() as conn:
            if resume:
                row = (
                    await conn.execute(
                        select(m.Match.id, m.Match.started_at)
                        .where(
                            m.Match.name == name,
                            m.Match.team_color == team_color,
                            m.Match.finished.is_(False),
                        )
                        .order_by(m.Match.id.desc())
                        .limit(1)
                    )
                ).first()
                if row is not None:
                    last = (
                        await conn.execute(
                            select(func.max(m.GameState.recorded_at)).where(
                                m.GameState.match_id == row.id
                            )
                        )
                    ).scalar()
                    if now - max(last or 0.0, row.started_at) <= resume_window:
                        self.match_id = row.id
                        return MatchInfo(row.id, name, True)
            result = await conn.execute(
                insert(m.Match).values(
                    name=name,
                    team_color=team_color,
                    team_name=team_name,
                    scheduler=scheduler,
                    parameters=dict(parameters),
                    started_at=now,
                    finished=False,
                    last_phase=0,
                )
            )
            key = result.inserted_primary_key
            assert key is not None
            self.match_id = int(key[0])
        return MatchInfo(self.match_id, name, False)

    # -- the core's events (teamserver.events.MatchRecord) ---------------------------------
    def record(self, event: ev.MatchEvent) -> None:
        """Queue the rows of ``event``; an :data:`~teamserver.events.Acknowledged` event is
        reported by :meth:`settled` once its row is committed or refused."""
        settles = event if isinstance(event, _ACKNOWLEDGED) else None  # one row each
        for row in rows_of(event, self.match_id, self.wall_clock()):
            table = row.model.__table__
            self.writer.put(Write(table, row.values, row.kind, row.keys, settles=settles))  # type: ignore[arg-type]

    def _settle(self, event: object, refused: str | None) -> None:
        assert isinstance(event, _ACKNOWLEDGED)
        self._settled.append(ev.Settled(event, refused))

    def settled(self) -> list[ev.Settled]:
        settled, self._settled = self._settled, []
        return settled

    async def load(self, match_id: int | None = None) -> Snapshot:
        """Everything a restarted teamserver needs of a match (committed rows only)."""
        return await load_snapshot(self.engine, self.match_id if match_id is None else match_id)
