"""Store fixtures: every store test runs on SQLite and on a real PostgreSQL server.

PostgreSQL tests need a server URL in RCLL_TEST_POSTGRES_URL (``eval "$(.ci/postgres.sh)"``
starts one); without it, and only then, they are skipped.
"""

from __future__ import annotations

import os
from collections.abc import AsyncIterator
from pathlib import Path

import pytest

from teamserver.store.engine import make_engine
from teamserver.store.schema import downgrade

POSTGRES_URL = os.environ.get("RCLL_TEST_POSTGRES_URL", "")


@pytest.fixture(params=["sqlite", "postgresql"])
async def store_url(request: pytest.FixtureRequest, tmp_path: Path) -> AsyncIterator[str]:
    if request.param == "sqlite":
        yield f"sqlite+aiosqlite:///{tmp_path / 'store.sqlite'}"
        return
    if not POSTGRES_URL:
        if os.environ.get("CI"):  # CI installs and starts a server: its absence is a failure
            pytest.fail("no PostgreSQL server in CI: RCLL_TEST_POSTGRES_URL is not set")
        pytest.skip("no PostgreSQL server: set RCLL_TEST_POSTGRES_URL (see .ci/postgres.sh)")
    engine = make_engine(POSTGRES_URL)
    try:
        await downgrade(engine, "base")  # a clean database for every test
    finally:
        await engine.dispose()
    yield POSTGRES_URL
