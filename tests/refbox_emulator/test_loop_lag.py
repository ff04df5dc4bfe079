"""The emulator's loop lag monitor: the worst lateness of its wake-ups, and the bound it gives."""

from __future__ import annotations

import asyncio
import time

import pytest

from refbox_emulator.loop_lag import LoopLag


def test_the_worst_lateness_is_kept_and_the_bound_adds_a_period() -> None:
    lag = LoopLag(period=0.02)
    for planned, now in [(1.0, 1.001), (2.0, 2.05), (3.0, 3.0)]:
        lag.woke(planned, now)
    assert lag.worst == pytest.approx(0.05)
    assert lag.bound == pytest.approx(0.07)
    with pytest.raises(ValueError):
        LoopLag(period=0)


async def test_a_stalled_loop_shows_as_lateness() -> None:
    lag = LoopLag(period=0.01)
    task = asyncio.get_running_loop().create_task(lag.run())
    await asyncio.sleep(0.03)
    time.sleep(0.2)  # the loop stalls: nothing runs for 0.2 s
    await asyncio.sleep(0.03)
    task.cancel()
    assert lag.bound >= 0.2  # however loaded the machine: a stall only ever adds to it
