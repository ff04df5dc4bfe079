"""Shared test configuration.

Every async test runs under both the default asyncio loop and uvloop. Timeouts in tests are
multiples of ``UNIT`` (seconds), tunable with the environment variable RCLL_TEST_UNIT for slow
machines, as python-websockets does.
"""

from __future__ import annotations

import asyncio
import os
from collections.abc import Callable, Mapping
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

UNIT = float(os.environ.get("RCLL_TEST_UNIT", "1.0"))
SHARED = Path(__file__).resolve().parent.parent.parent / "shared"
if not SHARED.exists():  # CI lays shared/ beside the clone, as for the developers
    SHARED = Path(os.environ.get("RCLL_SHARED", "/work/shared"))
SPEC = SHARED / "spec"

# Property tests: 10,000 examples in CI (the acceptance figure), fewer for a quick local run.
settings.register_profile(
    "ci", max_examples=10_000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=500, deadline=None)
# tools/mutation.py: every mutant runs its tests, so property tests run few examples there.
settings.register_profile("mutation", max_examples=50, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


def _loop_factories() -> dict[str, Callable[[], asyncio.AbstractEventLoop]]:
    factories: dict[str, Callable[[], asyncio.AbstractEventLoop]] = {
        "asyncio": asyncio.new_event_loop
    }
    try:
        import uvloop
    except ImportError:  # pragma: no cover - uvloop is a declared dependency on Linux
        return factories
    factories["uvloop"] = uvloop.new_event_loop
    return factories


def pytest_asyncio_loop_factories(
    config: pytest.Config, item: pytest.Item
) -> Mapping[str, Callable[[], asyncio.AbstractEventLoop]]:
    return _loop_factories()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """pytest-timeout's limits are liveness bounds like every other timeout here: scale them
    with ``UNIT`` too (the closest ``timeout`` mark, else the ini's ``timeout``)."""
    if UNIT == 1.0:
        return
    default = float(config.getini("timeout") or 0)
    for item in items:
        mark = item.get_closest_marker("timeout")
        limit = float(mark.args[0]) if mark is not None and mark.args else default
        if limit > 0:
            item.add_marker(pytest.mark.timeout(limit * UNIT), append=False)
