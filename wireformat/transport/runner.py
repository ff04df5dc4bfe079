"""How the processes run their event loop: ``run(main())`` as ``asyncio.run``, on uvloop where
it is installed (a declared dependency on Linux). A lockstep match's ten processes pass tens
of thousands of small frames per game minute; measured here, a tick/ack round trip between two
processes costs each side 40-45 us of CPU on uvloop against 56-66 us on asyncio's own loop."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Coroutine
from typing import Any, TypeVar

from wireformat.transport import report

T = TypeVar("T")


def loop_factory() -> Callable[[], asyncio.AbstractEventLoop] | None:
    """uvloop's ``new_event_loop``, or None (asyncio's default) where uvloop is missing."""
    try:
        import uvloop
    except ImportError:  # pragma: no cover - uvloop is a declared dependency on Linux
        return None
    return uvloop.new_event_loop


def run(main: Coroutine[Any, Any, T]) -> T:
    """Run ``main`` to its end on a new event loop (see the module docstring), writing the
    listening sockets' counters to the log as it goes (:mod:`wireformat.transport.report`)."""
    with asyncio.Runner(loop_factory=loop_factory()) as runner:
        return runner.run(_with_reports(main, report.interval_from_environment()))


async def _with_reports(main: Coroutine[Any, Any, T], interval: float) -> T:
    if interval <= 0:
        return await main
    reporter = asyncio.get_running_loop().create_task(report.report_periodically(interval))
    try:
        return await main
    finally:
        reporter.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await reporter
