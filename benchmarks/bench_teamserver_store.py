"""Store ingest: observations per second committed (issue 9 point 4: >= 5,000/s on SQLite).

Run: ``python benchmarks/bench_teamserver_store.py [--observations N] [--url URL]``. The
observations are queued as the robot server queues them (one row each, an ack callback per row)
and counted when their commit has run the callback, so the figure is acknowledged observations
per second. Baseline in the same run: the same rows as one plain executemany per batch without
the writer (the database's own ceiling on this machine).
"""

from __future__ import annotations

import argparse
import asyncio
import random
import tempfile
import time
from pathlib import Path

from sqlalchemy.dialects import sqlite

from field_model import MACHINE_NAMES
from teamserver.events import ObservationAccepted
from teamserver.knowledge import MachineSighting
from teamserver.store import models as m
from teamserver.store.store import Store


async def ingest(url: str, n: int) -> tuple[float, int]:
    store = Store(url)
    await store.open()
    await store.begin_match("bench", 0, "bench", "exploration", {})
    rng = random.Random(1)
    acked = 0
    start = time.perf_counter()
    for i in range(n):
        sighting = MachineSighting(
            1 + i % 3, rng.randint(1, 24), rng.choice(MACHINE_NAMES), 0.9, i * 0.01
        )
        store.record(ObservationAccepted(i + 1, i + 1, sighting))
        if i % 500 == 499:
            await asyncio.sleep(0)  # robots' messages arrive over time; let the writer run
            acked += len(store.settled())
    await store.flush()
    acked += len(store.settled())
    elapsed = time.perf_counter() - start
    batches = store.writer.stats.batches
    await store.close()
    assert acked == n
    return n / elapsed, batches


async def ceiling(url: str, n: int) -> float:
    store = Store(url)
    await store.open()
    await store.begin_match("bench-raw", 0, "bench", "exploration", {})
    rows = [
        {
            "match_id": store.match_id, "robot_id": 1, "robot_observation_id": i, "arrival": i,
            "machine_name": "C-BS", "machine_zone": 9, "machine_zone_confidence": 0.9,
            "observation_time_game": 0.0, "observation_time_absolut": None,
        }
        for i in range(n)
    ]  # fmt: skip
    start = time.perf_counter()
    async with store.engine.begin() as conn:
        await conn.execute(sqlite.insert(m.RobotObservation).on_conflict_do_nothing(), rows)
    elapsed = time.perf_counter() - start
    await store.close()
    return n / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--observations", type=int, default=50_000)
    parser.add_argument("--url", help="store URL (default: a fresh SQLite file)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        url = args.url or f"sqlite+aiosqlite:///{Path(tmp) / 'bench.sqlite'}"
        rate, batches = asyncio.run(ingest(url, args.observations))
        raw = asyncio.run(ceiling(url, args.observations)) if url.startswith("sqlite") else None
    print(f"store ingest: {rate:,.0f} observations/s acknowledged ({batches} commits)")
    if raw is not None:
        print(f"baseline (one executemany, no writer): {raw:,.0f} rows/s; ratio {rate / raw:.2f}")
    verdict = "meets" if rate >= 5000 else "MISSES"
    print(f"target >= 5,000 observations/s: {verdict}")


if __name__ == "__main__":
    main()
