"""Leftovers of an earlier attempt of a run are found by the run's folder on their command line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from match_runner.sweep.leftovers import kill_leftovers, leftover_pids
from tests.conftest import UNIT


def _fake_proc(root: Path, commands: dict[int, bytes]) -> Path:
    for pid, command in commands.items():
        (root / str(pid)).mkdir(parents=True)
        (root / str(pid) / "cmdline").write_bytes(command)
    (root / "self").mkdir()
    return root


def test_only_processes_naming_the_run_folder_are_leftovers(tmp_path: Path) -> None:
    run = tmp_path / "sweep" / "runs" / "k0.5-omin0-run01"
    head = b"python3\x00-m\x00refbox_emulator\x00--log-file\x00"
    store = b"python3\x00-m\x00teamserver\x00--store-url\x00sqlite+aiosqlite:///"
    proc = _fake_proc(
        tmp_path / "proc",
        {
            11: head + f"{run}/refbox.log.jsonl".encode(),
            12: store + f"{run}/teamserver-cyan.sqlite".encode(),
            13: head + f"{run}0/refbox.log.jsonl".encode(),  # another run whose name starts so
            14: b"bash\x00",
        },
    )
    assert leftover_pids(run, proc) == [11, 12]


def test_a_leftover_process_is_killed(tmp_path: Path) -> None:
    run = tmp_path / "runs" / "r1"
    run.mkdir(parents=True)
    child = subprocess.Popen(
        [sys.executable, "-c", "import time; time.sleep(60)", f"{run}/marker"],
        start_new_session=True,
    )
    try:
        assert kill_leftovers(run) == [child.pid]
        assert child.wait(timeout=10 * UNIT) == -9
        assert leftover_pids(run) == []
    finally:
        if child.poll() is None:
            os.kill(child.pid, 9)
