"""Batched writes off the decision path: rows are queued at once, committed in batches.

:meth:`StoreWriter.put` never waits; a background task waits ``linger`` wall seconds after a row
arrives (0.1 s: a few transactions a second, not one per row or two; a transaction costs
milliseconds of CPU), then takes everything queued so far (up to ``max_batch`` rows), writes it in
one transaction (consecutive rows of one table and kind as one executemany), commits, and only then
runs each row's ``on_commit`` callback: that is where an observation becomes acknowledged. A failing
commit is retried with backoff and nothing is dropped; a row that violates a uniqueness constraint
is skipped (``INSERT_NEW``, for observations a robot re-sent) or updated (``UPSERT``). A commit that
fails because the database is unreachable or busy is retried with backoff and nothing is dropped; a
batch that fails for another reason is written row by row, and a row that the database refuses is
logged and dropped without its callback (an observation then stays unacknowledged, and its robot
sends it again)."""

from __future__ import annotations

import asyncio
import contextlib
import enum
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import structlog
from sqlalchemy import Table, update
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.exc import DBAPIError, OperationalError, SQLAlchemyError
from sqlalchemy.ext.asyncio import AsyncConnection, AsyncEngine

log = structlog.get_logger("teamserver.store")


class WriteKind(enum.Enum):
    INSERT = "insert"
    INSERT_NEW = "insert-new"  # skip rows that violate a unique index
    UPSERT = "upsert"
    UPDATE = "update"  # update where the key columns match


@dataclass(frozen=True, slots=True)
class Write:
    table: Table
    values: dict[str, Any]
    kind: WriteKind = WriteKind.INSERT
    keys: tuple[str, ...] = ()  # conflict target (UPSERT) or match columns (UPDATE)
    on_commit: Callable[[], None] | None = None


@dataclass
class WriterStats:
    rows: int = 0
    batches: int = 0
    failures: int = 0
    largest_batch: int = 0


@dataclass
class _Flush:
    done: asyncio.Future[None] = field(
        default_factory=lambda: asyncio.get_running_loop().create_future()
    )


class StoreWriter:
    """One writer task per engine."""

    def __init__(self, engine: AsyncEngine, max_batch: int = 5000, linger: float = 0.1) -> None:
        self.engine = engine
        self.max_batch = max_batch
        self.linger = linger
        self.stats = WriterStats()
        self._queue: asyncio.Queue[Write | _Flush] = asyncio.Queue()
        self._task: asyncio.Task[None] | None = None
        self._dialect = engine.dialect.name

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._run(), name="store-writer")

    def put(self, write: Write) -> None:
        """Queue one row; returns at once."""
        self._queue.put_nowait(write)

    @property
    def pending(self) -> int:
        return self._queue.qsize()

    async def flush(self) -> None:
        """Wait until everything queued before this call is committed."""
        marker = _Flush()
        self._queue.put_nowait(marker)
        await marker.done

    async def close(self) -> None:
        """Commit what is queued, then stop."""
        if self._task is None:
            return
        await self.flush()
        self._task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await self._task
        self._task = None

    async def _run(self) -> None:
        while True:
            batch: list[Write] = []
            markers: list[_Flush] = []
            item = await self._queue.get()
            if self.linger > 0 and not isinstance(item, _Flush):
                # Let a batch gather: a transaction costs milliseconds of CPU whatever its
                # size, and rows come a few at a time (beacons, observations, decisions).
                await asyncio.sleep(self.linger)
            while True:
                if isinstance(item, _Flush):
                    markers.append(item)
                    break  # commit what is before the marker, then release it
                batch.append(item)
                if len(batch) >= self.max_batch or self._queue.empty():
                    break
                item = self._queue.get_nowait()
            if batch:
                await self._commit(batch)
            for marker in markers:
                if not marker.done.done():
                    marker.done.set_result(None)

    async def _commit(self, batch: list[Write]) -> None:
        delay = 0.05
        while True:
            try:
                await self._write(batch)
                committed = batch
                break
            except (OperationalError, ConnectionError, OSError) as error:
                self.stats.failures += 1
                log.warning("store unavailable; retrying", error=str(error), rows=len(batch))
                await asyncio.sleep(delay)
                delay = min(2.0, delay * 2)
            except (SQLAlchemyError, DBAPIError) as error:
                self.stats.failures += 1
                log.warning("store batch refused; writing row by row", error=str(error))
                committed = []
                for write in batch:
                    try:
                        await self._write([write])
                        committed.append(write)
                    except SQLAlchemyError as row_error:
                        log.error("store row dropped", table=write.table.name, error=str(row_error))
                break
        self.stats.rows += len(committed)
        self.stats.batches += 1
        self.stats.largest_batch = max(self.stats.largest_batch, len(batch))
        for write in committed:
            if write.on_commit is not None:
                try:
                    write.on_commit()
                except Exception:  # a callback must not stop the writer
                    log.exception("store on_commit callback failed")

    async def _write(self, batch: list[Write]) -> None:
        async with self.engine.begin() as conn:
            for (table, kind, keys, _columns), group in itertools.groupby(
                batch, key=lambda w: (w.table, w.kind, w.keys, tuple(w.values))
            ):
                await self._execute(conn, table, kind, keys, [w.values for w in group])

    async def _execute(
        self,
        conn: AsyncConnection,
        table: Table,
        kind: WriteKind,
        keys: tuple[str, ...],
        rows: list[dict[str, Any]],
    ) -> None:
        if kind is WriteKind.UPDATE:
            for row in rows:
                where = [table.c[k] == row[k] for k in keys]
                values = {k: v for k, v in row.items() if k not in keys}
                await conn.execute(update(table).where(*where).values(**values))
            return
        insert = postgresql.insert if self._dialect == "postgresql" else sqlite.insert
        stmt = insert(table)
        if kind is WriteKind.INSERT_NEW:
            stmt = stmt.on_conflict_do_nothing()
        elif kind is WriteKind.UPSERT:
            columns = {c for row in rows for c in row} - set(keys)
            stmt = stmt.on_conflict_do_update(
                index_elements=list(keys), set_={c: stmt.excluded[c] for c in columns}
            )
        await conn.execute(stmt, rows)
