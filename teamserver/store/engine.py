"""One place that makes the async engine: URL defaults, SQLite pragmas, pool settings."""

from __future__ import annotations

from typing import Any

from sqlalchemy import event
from sqlalchemy.engine import make_url
from sqlalchemy.ext.asyncio import AsyncEngine, create_async_engine

DEFAULT_URL = "sqlite+aiosqlite:///teamserver.sqlite"


def normalise_url(url: str) -> str:
    """Give plain ``sqlite://`` and ``postgresql://`` URLs their async drivers."""
    parsed = make_url(url)
    if parsed.drivername in ("sqlite", "sqlite+pysqlite"):
        parsed = parsed.set(drivername="sqlite+aiosqlite")
    elif parsed.drivername in ("postgresql", "postgres", "postgresql+psycopg2"):
        parsed = parsed.set(drivername="postgresql+asyncpg")
    return parsed.render_as_string(hide_password=False)


def is_sqlite(url: str) -> bool:
    return make_url(url).get_backend_name() == "sqlite"


def _sqlite_pragmas(busy_timeout: float) -> Any:
    def set_pragmas(dbapi_connection: Any, _record: Any) -> None:
        # WAL lets readers (a report tool, a test) run beside the writer; NORMAL sync is durable
        # at every WAL checkpoint and safe against a process kill (not against power loss).
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.execute(f"PRAGMA busy_timeout={round(busy_timeout * 1000)}")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.close()

    return set_pragmas


def make_engine(url: str = DEFAULT_URL, busy_timeout: float = 10.0) -> AsyncEngine:
    """The async engine for a store URL (SQLite file or PostgreSQL server); a write to a
    SQLite file another program holds waits at most ``busy_timeout`` seconds."""
    url = normalise_url(url)
    if is_sqlite(url):
        engine = create_async_engine(url, connect_args={"timeout": busy_timeout})
        event.listen(engine.sync_engine, "connect", _sqlite_pragmas(busy_timeout))
        return engine
    return create_async_engine(url, pool_size=5, max_overflow=5, pool_pre_ping=True)
