"""Child processes of a run: start with output to a file (``start_child``: and wait until the
child's own log says it listens), stop gently, then firmly."""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from match_runner.processes.ports import Ports


class EnvironmentError_(RuntimeError):
    """The environment could not be brought up (a process died or never answered)."""


@dataclass
class Child:
    """One child process whose stdout and stderr go to ``log_path``."""

    name: str
    args: list[str]
    log_path: Path
    process: asyncio.subprocess.Process | None = None
    env: dict[str, str] | None = None  # variables set for the child on top of ours
    _log: IO[bytes] | None = field(default=None, repr=False)

    async def start(self, append: bool = False) -> None:
        """Start the process (again, with ``append``: after its output so far)."""
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        if self._log is not None:
            self._log.close()
        self._log = self.log_path.open("ab" if append else "wb")
        # Its own session: a Ctrl-C in the terminal reaches only the runner, which then stops
        # its children in order, each with one SIGINT (a second one means "exit at once").
        env = None if self.env is None else {**os.environ, **self.env}
        self.process = await asyncio.create_subprocess_exec(
            *self.args,
            stdout=self._log,
            stderr=asyncio.subprocess.STDOUT,
            start_new_session=True,
            env=env,
        )

    @property
    def running(self) -> bool:
        return self.process is not None and self.process.returncode is None

    @property
    def returncode(self) -> int | None:
        return None if self.process is None else self.process.returncode

    async def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT (the processes write their reports and pictures), then SIGKILL."""
        if self.process is None:
            return None
        if self.process.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                self.process.send_signal(signal.SIGINT)
            try:
                await asyncio.wait_for(self.process.wait(), timeout)
            except TimeoutError:
                with contextlib.suppress(ProcessLookupError):
                    self.process.kill()
                await self.process.wait()
        if self._log is not None:
            self._log.close()
            self._log = None
        return self.process.returncode

    async def kill(self) -> int | None:
        """SIGKILL, as a crash: nothing is flushed."""
        if self.process is None:
            return None
        if self.process.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                self.process.kill()
        return await self.process.wait()

    def tail(self, lines: int = 15) -> str:
        """The last lines of the child's output, for error messages."""
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])


def python_module(module: str, *args: str) -> list[str]:
    """The command line that runs ``python -m module args`` with this interpreter."""
    return [sys.executable, "-m", module, *args]


async def start_child(
    child: Child, log_path: Path, event: str, timeout: float, ports: Ports
) -> None:
    """Start ``child`` and wait until its own structured log says ``event`` (it listens):
    a port that answers could be another program's, a log line of our child cannot."""
    offset = log_path.stat().st_size if log_path.exists() else 0
    await child.start()
    deadline = time.monotonic() + timeout
    while not _logged(log_path, offset, event):
        if not child.running:
            raise EnvironmentError_(_start_failure(child, ports))
        if time.monotonic() > deadline:
            raise EnvironmentError_(
                f"{child.name} did not start in {timeout:g} s (its output: {child.log_path})"
            )
        await asyncio.sleep(0.05)


def _logged(log_path: Path, offset: int, event: str) -> bool:
    """``event`` is in a JSON log line written after ``offset``."""
    try:
        with log_path.open("rb") as log:
            log.seek(offset)
            lines = log.read().splitlines()
    except OSError:
        return False
    for line in lines:
        with contextlib.suppress(ValueError):
            entry = json.loads(line)
            if isinstance(entry, dict) and entry.get("event") == event:
                return True
    return False


def _start_failure(child: Child, ports: Ports) -> str:
    """One line on why ``child`` exited at start."""
    tail = [line.strip() for line in child.tail(40).splitlines() if line.strip()]
    where = f"(its output: {child.log_path})"
    if any("Address already in use" in line or "Errno 98" in line for line in tail):
        udp = sorted({*ports.public, *ports.cyan, *ports.magenta})
        return (
            f"{child.name} could not listen: one of its ports (referee box TCP "
            f"{ports.refbox_tcp}, UDP {udp[0]}-{udp[-1]}, robots {ports.robots}) is already in"
            f" use, probably by another referee box or simulator; move every port of this run"
            f" with --port-base {where}"
        )
    last = tail[-1] if tail else "no output"
    return f"{child.name} exited at start with code {child.returncode}: {last} {where}"
