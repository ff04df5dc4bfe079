"""How every process stops on a signal.

The first SIGINT or SIGTERM asks the process to stop cleanly: it sets the process's stop event,
the process closes its links and flushes what it holds (the teamserver its store, the referee box
its report) and exits 0. A second SIGINT or SIGTERM while that runs ends the process at once, with
the shell's code for the signal (130, 143): a user who presses Ctrl-C twice, or a supervisor that
signals again, never waits on a shutdown that hangs.
"""

from __future__ import annotations

import asyncio
import os
import signal
import sys
from collections.abc import Callable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def exit_at_once(signum: int) -> None:
    """End the process now, without cleaning up (the second signal)."""
    sys.stderr.write(f"{signal.Signals(signum).name} again: exiting at once\n")
    sys.stderr.flush()
    os._exit(128 + signum)


class StopSignals:
    """The signal policy above, for one event loop and one stop event."""

    def __init__(self, stop: asyncio.Event, exit_now: Callable[[int], None] = exit_at_once) -> None:
        self.stop = stop
        self._exit_now = exit_now

    def received(self, signum: int) -> None:
        """One stop signal arrived."""
        if self.stop.is_set():
            self._exit_now(signum)
        else:
            self.stop.set()

    def install(self, loop: asyncio.AbstractEventLoop) -> None:
        """Handle SIGINT and SIGTERM on ``loop`` (the main thread's)."""
        for sig in STOP_SIGNALS:
            loop.add_signal_handler(sig, self.received, sig)


def stop_on_signals(stop: asyncio.Event) -> None:
    """Set ``stop`` on the first SIGINT/SIGTERM, exit at once on the second."""
    StopSignals(stop).install(asyncio.get_running_loop())
