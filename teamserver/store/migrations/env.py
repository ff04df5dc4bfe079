"""Alembic environment: runs on the connection that :func:`teamserver.store.schema.upgrade` hands
over (set in ``config.attributes``), so migrations work on the async engines of both dialects."""

from __future__ import annotations

from alembic import context

from teamserver.store.models import Base

target_metadata = Base.metadata


def run_migrations() -> None:
    connection = context.config.attributes.get("connection")
    if connection is None:
        raise RuntimeError("run migrations through teamserver.store.schema.upgrade()")
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        render_as_batch=connection.dialect.name == "sqlite",
    )
    with context.begin_transaction():
        context.run_migrations()


run_migrations()
