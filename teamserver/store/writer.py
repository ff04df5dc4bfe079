"""Batched writes off the decision path: rows are queued at once, committed in batches.

:meth:`StoreWriter.put` never waits; a background task waits ``linger`` wall seconds after a row
arrives (0.1 s: a few transactions a second, not one per row or two; a transaction costs
milliseconds of CPU), then takes everything queued so far (up to ``max_batch`` rows), writes it in
one transaction (consecutive rows of one table and kind as one executemany), commits, and only then
runs each row's ``on_commit`` callback, and ``on_settled`` for a row that ``settles`` something:
that is where an observation becomes durable, then acknowledged. A row that violates a
uniqueness constraint is skipped (``INSERT_NEW``, for observations a robot re-sent) or updated
(``UPSERT``).

Errors: a commit that fails because the database is unreachable or busy is retried with backoff
and nothing is dropped, for up to ``give_up`` wall seconds. A batch that fails for any other
reason (a constraint, a value the column cannot hold) is written row by row: the rows that fail
then are refused, logged, and their ``on_refuse`` callback (or ``on_settled``) gets the error (the
teamserver tells the robot), and the others are committed. The writer is broken, and says so through
``on_broken`` and :attr:`StoreWriter.broken`, when the database stays unavailable for ``give_up``
seconds, when ``max_refused`` rows in a row are refused with none committed between them (the
database refuses everything: a corrupt or read-only file), or when the writer task itself fails;
from then on nothing is written and :meth:`flush` and :meth:`close` return at once."""

from __future__ import annotations

import asyncio
import contextlib
import enum
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import structlog
from sqlalchemy import Table, update
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.exc import OperationalError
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
    on_refuse: Callable[[str], None] | None = None  # the row was refused: why
    settles: object | None = None  # given to the writer's on_settled once committed or refused


@dataclass
class WriterStats:
    rows: int = 0
    batches: int = 0
    failures: int = 0
    refused: int = 0
    largest_batch: int = 0


class StoreBroken(RuntimeError):
    """The store cannot keep what the teamserver gives it."""


class _RowsRefused(Exception):
    """A write failed for a reason that is the rows' own (not the database's availability)."""


#: errors of an unreachable or busy database: retried
UNAVAILABLE = (OperationalError, ConnectionError, OSError)


@dataclass
class _Flush:
    done: asyncio.Future[None] = field(
        default_factory=lambda: asyncio.get_running_loop().create_future()
    )


class StoreWriter:
    """One writer task per engine."""

    def __init__(
        self,
        engine: AsyncEngine,
        max_batch: int = 5000,
        linger: float = 0.1,
        give_up: float = 30.0,
        max_refused: int = 50,
    ) -> None:
        self.engine = engine
        self.max_batch = max_batch
        self.linger = linger
        self.give_up = give_up
        self.max_refused = max_refused
        self.stats = WriterStats()
        self.broken: str | None = None
        self.on_broken: Callable[[str], None] | None = None
        # (what a row settles, None or why it was refused); one callable for every row, not
        # two closures per row (an observation is a row: the ingest rate counts)
        self.on_settled: Callable[[object, str | None], None] | None = None
        self._refused_in_a_row = 0
        self.unavailable = False  # the latest write found the store unavailable (retrying)
        self._markers: list[_Flush] = []
        self._queue: asyncio.Queue[Write | _Flush] = asyncio.Queue()
        self._task: asyncio.Task[None] | None = None
        self._dialect = engine.dialect.name

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(
                self._supervised(), name="store-writer"
            )

    def put(self, write: Write) -> None:
        """Queue one row; returns at once (a broken writer drops it)."""
        if self.broken is None:
            self._queue.put_nowait(write)

    @property
    def pending(self) -> int:
        return self._queue.qsize()

    async def flush(self) -> None:
        """Wait until everything queued before this call is committed (or the writer broke,
        or was never started)."""
        if self.broken is not None or self._task is None or self._task.done():
            return
        marker = _Flush()
        self._queue.put_nowait(marker)
        await marker.done

    async def close(self, timeout: float = 1.0) -> None:
        """Commit what is queued (waiting at most ``timeout`` seconds, not at all while the
        store is unavailable: a database that does not answer must not hold a shutdown), then
        stop."""
        if self._task is None:
            return
        if self.unavailable:  # no use waiting: the store has not taken a write for a while
            log.error("store writer stopped with rows unwritten", pending=self._queue.qsize())
        else:
            try:
                await asyncio.wait_for(self.flush(), timeout)
            except TimeoutError:
                log.error("store writer stopped with rows unwritten", pending=self._queue.qsize())
        self._task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await self._task
        self._task = None

    async def _supervised(self) -> None:
        """The writer loop; any way it ends other than a cancel breaks the writer."""
        try:
            await self._run()
        except asyncio.CancelledError:
            raise
        except StoreBroken as error:
            self._break(str(error))
        except Exception as error:  # a bug in the loop must not pass silently
            log.exception("store writer failed")
            self._break(f"the store writer failed: {error!r}")

    def _break(self, reason: str) -> None:
        self.broken = reason
        log.error("store broken", reason=reason, dropped=self._queue.qsize())
        waiting = list(self._markers)
        while not self._queue.empty():
            item = self._queue.get_nowait()
            if isinstance(item, _Flush):
                waiting.append(item)
        for marker in waiting:  # release whoever waits for a flush
            if not marker.done.done():
                marker.done.set_result(None)
        if self.on_broken is not None:
            self.on_broken(reason)

    async def _run(self) -> None:
        while True:
            batch: list[Write] = []
            markers: list[_Flush] = []
            self._markers = markers  # released by _break if this batch breaks the writer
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
        refused: list[tuple[Write, str]] = []
        try:
            await self._retrying(batch)
            committed = batch
        except _RowsRefused as error:
            self.stats.failures += 1
            log.warning("store batch refused; writing row by row", error=str(error))
            committed = []
            for write in batch:
                try:
                    await self._retrying([write])
                    committed.append(write)
                except _RowsRefused as row_error:
                    refused.append((write, str(row_error)))
        self.stats.rows += len(committed)
        self.stats.batches += 1
        self.stats.largest_batch = max(self.stats.largest_batch, len(batch))
        settled = self.on_settled
        for write in committed:
            _call(write.on_commit)
            if write.settles is not None and settled is not None:
                _call(settled, write.settles, None)
        for write, why in refused:
            self.stats.refused += 1
            log.error("store row refused", table=write.table.name, error=why)
            _call(write.on_refuse, why)
            if write.settles is not None and settled is not None:
                _call(settled, write.settles, why)
        self._refused_in_a_row = 0 if committed else self._refused_in_a_row + len(refused)
        if self._refused_in_a_row >= self.max_refused:
            last = refused[-1][1] if refused else ""
            raise StoreBroken(f"the store refused {self._refused_in_a_row} rows in a row: {last}")

    async def _retrying(self, batch: list[Write]) -> None:
        """Write and commit, retrying while the database is unavailable (up to ``give_up``
        seconds); raises _RowsRefused for any other error."""
        delay, started = 0.05, time.monotonic()
        while True:
            try:
                await self._write(batch)
                self.unavailable = False
                return
            except asyncio.CancelledError:
                raise
            except UNAVAILABLE as error:
                self.unavailable = True
                self.stats.failures += 1
                if time.monotonic() - started >= self.give_up:
                    raise StoreBroken(
                        f"the store has been unavailable for {self.give_up:g} s: {_first(error)}"
                    ) from error
                log.warning("store unavailable; retrying", error=_first(error), rows=len(batch))
                await asyncio.sleep(delay)
                delay = min(2.0, delay * 2)
            except Exception as error:  # the rows' own fault, e.g. a value out of range
                self.unavailable = False  # the store answered
                raise _RowsRefused(f"{type(error).__name__}: {_first(error)}") from error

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


def _first(error: BaseException) -> str:
    """The first line of an error (SQLAlchemy appends the statement and its parameters)."""
    return (str(error).splitlines() or [""])[0][:300]


def _call(callback: Callable[..., None] | None, *args: Any) -> None:
    if callback is None:
        return
    try:
        callback(*args)
    except Exception:  # a callback must not stop the writer
        log.exception("store callback failed")
