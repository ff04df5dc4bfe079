"""How long a match's processes waited for a CPU: the run-queue wait the kernel counts for each
thread (``/proc/PID/task/TID/schedstat``, its second field, in nanoseconds).

A drill's wall-time bound (a link back within 5 s) is judged on the wall time less what the
match's processes waited for a CPU meanwhile: on an idle machine that is the wall time itself;
on a loaded one, the part the machine's load added is taken off, so the verdict does not depend
on how busy the machine is (the time and the wait are both printed). Without schedstat (a
kernel without it), the wait is unknown and the bound is judged on the wall time alone.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from match_runner.match.match import Match

PROC = Path("/proc")


def process_wait(pid: int, proc: Path = PROC) -> float | None:
    """Seconds the threads of ``pid`` have waited on a run queue; None if not readable."""
    total, seen = 0, False
    try:
        tasks = list((proc / str(pid) / "task").iterdir())
    except OSError:
        return None
    for task in tasks:
        try:
            fields = (task / "schedstat").read_text().split()
        except OSError:
            continue  # the thread ended meanwhile
        if len(fields) >= 2:
            total += int(fields[1])
            seen = True
    return total / 1e9 if seen else None


@dataclass
class CpuWait:
    """Samples of the processes' total run-queue wait; ``waited(start, end)`` between two wall
    times. A process that ended keeps the wait it had (its last sample)."""

    proc: Path = PROC
    samples: list[tuple[float, float]] = field(default_factory=list)
    _last: dict[int, float] = field(default_factory=dict)

    def sample(self, pids: Iterable[int], wall: float) -> None:
        for pid in pids:
            wait = process_wait(pid, self.proc)
            if wait is not None:
                self._last[pid] = max(self._last.get(pid, 0.0), wait)
        if self._last:
            self.samples.append((wall, sum(self._last.values())))

    def waited(self, start: float, end: float) -> float | None:
        """Seconds waited from the last sample at or before ``start`` to the first at or after
        ``end`` (so at least all of it); None without samples."""
        if not self.samples:
            return None
        before = [w for t, w in self.samples if t <= start] or [self.samples[0][1]]
        after = [w for t, w in self.samples if t >= end] or [self.samples[-1][1]]
        return max(0.0, after[0] - before[-1])


@dataclass
class CpuWaitHook:
    """A match hook that samples the run-queue wait of every child and of this process (the
    referee's) at each look at the match."""

    wait: CpuWait = field(default_factory=CpuWait)

    async def poll(self, match: Match) -> None:
        pids = [c.process.pid for c in match.children if c.process is not None]
        self.wait.sample([*pids, os.getpid()], time.time())
