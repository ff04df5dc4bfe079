"""Processes an earlier attempt of a run left behind.

A match's programs run in their own sessions (a Ctrl-C reaches only the runner, which stops
them in order). When a worker process dies without stopping its match (killed with its whole
process group, SIGKILL, a lost machine), the programs go on, holding the run's ports. Every one
of them names the run's folder on its command line, so before a run is played again its
leftovers are found by that folder (Linux ``/proc``) and killed.
"""

from __future__ import annotations

import contextlib
import os
import signal
from pathlib import Path

PROC = Path("/proc")


def leftover_pids(run_dir: Path, proc: Path = PROC) -> list[int]:
    """The processes (other than this one) whose command line names ``run_dir``."""
    needle = str(run_dir.resolve()).encode() + b"/"
    found = []
    for entry in proc.glob("[0-9]*"):
        try:
            command = (entry / "cmdline").read_bytes()
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if needle in command and int(entry.name) != os.getpid():
            found.append(int(entry.name))
    return sorted(found)


def kill_leftovers(run_dir: Path, proc: Path = PROC) -> list[int]:
    """Kill what an earlier attempt of the run in ``run_dir`` left running; their ids."""
    pids = leftover_pids(run_dir, proc)
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)
    return pids
