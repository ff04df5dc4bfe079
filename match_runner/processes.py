"""Child processes of a run: start with output to a file, stop gently, then firmly."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO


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
