"""Where the team core's events are kept: the SQL store and an in-memory record.

The SQL store (:mod:`teamserver.store.store`): SQLAlchemy 2 async, SQLite (aiosqlite, WAL) by
default, PostgreSQL (asyncpg) by URL, schema versioned with Alembic
(:mod:`teamserver.store.schema`); :mod:`teamserver.store.rows` is the one place that turns events
into rows. :mod:`teamserver.store.memory` keeps the events in a list (no SQLAlchemy import), for
the core's tests."""
