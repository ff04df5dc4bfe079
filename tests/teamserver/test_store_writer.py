"""The store writer cannot die: a bad row is refused alone, a broken store says so at once.

On SQLite (the rows a robot can cause are the same on PostgreSQL; the refusal path is the
writer's own). Each test bounds its waits: without the fix the writer task ended and a flush
waited forever.
"""

from __future__ import annotations

import asyncio
import sqlite3
import time
from pathlib import Path

import pytest

from teamserver.events import ObservationAccepted
from teamserver.knowledge import MachineSighting
from teamserver.store import models as m
from teamserver.store.store import Store
from teamserver.store.writer import Write
from tests.conftest import UNIT

pytestmark = pytest.mark.timeout(60 * UNIT)


async def opened(path: Path, give_up: float = 30.0) -> Store:
    store = Store(f"sqlite+aiosqlite:///{path}", give_up=give_up)
    await store.open()
    await store.begin_match("t", 0, "A", "exploration", {})
    return store


def seen(oid: int) -> ObservationAccepted:
    return ObservationAccepted(oid, oid, MachineSighting(1, 3, "C-RS1"))


def settle(store: Store, acked: list[int], refused: list[tuple[int, str]]) -> None:
    for s in store.settled():
        assert isinstance(s.event, ObservationAccepted)
        if s.refused is None:
            acked.append(s.event.observation_id)
        else:
            refused.append((s.event.observation_id, s.refused))


def count(path: Path) -> int:
    with sqlite3.connect(path) as db:
        [(n,)] = db.execute("select count(*) from robot_observations")
    return int(n)


async def test_an_id_beyond_the_signed_column_is_refused_alone_and_the_writer_goes_on(
    tmp_path: Path,
) -> None:
    store = await opened(tmp_path / "s.sqlite")
    acked: list[int] = []
    refused: list[tuple[int, str]] = []
    try:
        for oid in (1, 2**63, 3):  # uint64 on the wire, BigInteger (signed) in the store
            store.record(seen(oid))
        await asyncio.wait_for(store.flush(), 10 * UNIT)
        settle(store, acked, refused)
        assert acked == [1, 3]
        assert [o for o, _ in refused] == [2**63] and "OverflowError" in refused[0][1]
        store.record(seen(4))
        await asyncio.wait_for(store.flush(), 10 * UNIT)
        settle(store, acked, refused)
        assert acked == [1, 3, 4] and store.writer.broken is None
        assert store.writer.stats.refused == 1 and count(tmp_path / "s.sqlite") == 3
    finally:
        await asyncio.wait_for(store.close(), 10 * UNIT)


async def test_a_store_that_refuses_every_row_is_broken_and_says_so(tmp_path: Path) -> None:
    store = await opened(tmp_path / "s.sqlite")
    store.writer.max_refused = 5
    broken: list[str] = []
    store.writer.on_broken = broken.append
    for i in range(8):  # rows that no database takes: a column that does not exist
        store.writer.put(Write(m.RobotObservation.__table__, {"no_such_column": i}))  # type: ignore[arg-type]
        await asyncio.sleep(0.15)  # one batch each
    await asyncio.wait_for(store.flush(), 10 * UNIT)
    assert broken and "5 rows in a row" in broken[0] and store.writer.broken == broken[0]
    started = time.monotonic()
    await asyncio.wait_for(store.close(), 10 * UNIT)
    assert time.monotonic() - started < 2.0


async def test_a_locked_store_is_broken_after_give_up_and_close_is_prompt(tmp_path: Path) -> None:
    path = tmp_path / "s.sqlite"
    store = await opened(path, give_up=0.5)
    broken: list[str] = []
    store.writer.on_broken = broken.append
    lock = sqlite3.connect(path, isolation_level=None)
    lock.execute("BEGIN EXCLUSIVE")  # another program holds the file: every write is refused
    try:
        store.record(seen(1))
        await asyncio.wait_for(store.flush(), 20 * UNIT)
        assert broken and "unavailable for 0.5 s" in broken[0] and "locked" in broken[0]
        store.record(seen(2))  # dropped, nothing waits
        started = time.monotonic()
        await asyncio.wait_for(store.close(), 10 * UNIT)
        assert time.monotonic() - started < 2.0
    finally:
        lock.close()


async def test_a_failing_writer_task_is_reported_not_silent(tmp_path: Path) -> None:
    store = await opened(tmp_path / "s.sqlite")
    broken: list[str] = []
    store.writer.on_broken = broken.append

    async def crash(batch: list[Write]) -> None:  # a bug in the writer itself
        raise RuntimeError("bug")

    store.writer._commit = crash  # type: ignore[method-assign]
    store.record(seen(1))
    await asyncio.wait_for(store.flush(), 10 * UNIT)
    assert broken == ["the store writer failed: RuntimeError('bug')"]
    await asyncio.wait_for(store.close(), 10 * UNIT)


async def test_close_while_the_store_is_locked_waits_for_no_flush(tmp_path: Path) -> None:
    """A row waits for a locked file (retried for 30 s): close does not wait for it to flush,
    only for the one short wait under way (a shutdown has 2 s in all)."""
    path = tmp_path / "s.sqlite"
    store = await opened(path, give_up=30.0)
    lock = sqlite3.connect(path, isolation_level=None)
    lock.execute("BEGIN EXCLUSIVE")
    try:
        store.record(seen(1))
        deadline = time.monotonic() + 10 * UNIT
        while not store.writer.unavailable:  # the writer is retrying now
            assert time.monotonic() < deadline
            await asyncio.sleep(0.02)
        started = time.monotonic()
        await asyncio.wait_for(store.close(), 10 * UNIT)
        assert time.monotonic() - started < 0.6 * UNIT
    finally:
        lock.close()
    assert count(path) == 0
