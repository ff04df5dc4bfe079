"""The teamserver's SQL store: SQLAlchemy 2 async, SQLite (aiosqlite, WAL) by default, PostgreSQL
(asyncpg) by URL, schema versioned with Alembic (:mod:`teamserver.store.schema`)."""
