"""Small helpers for tests on real loopback sockets."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable

from tests.conftest import UNIT


async def eventually(condition: Callable[[], bool], timeout: float = 2 * UNIT) -> None:
    """Wait until condition() holds; fail after timeout seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached in time")
        await asyncio.sleep(0.005)
