"""`rcll referee` drives a running referee box process over its TCP port, as the real refbox's
shell and instruct tools do."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import UNIT
from tests.support.netutil import free_tcp_port, free_udp_port

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def refbox(tmp_path_factory: pytest.TempPathFactory) -> Iterator[int]:
    port = free_tcp_port()
    ports = [str(free_udp_port()) for _ in range(6)]
    log = tmp_path_factory.mktemp("refbox") / "refbox.out"
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "refbox_emulator", "--tcp-port", str(port),
             "--public", f"{ports[0]}/{ports[1]}", "--cyan", f"{ports[2]}/{ports[3]}",
             "--magenta", f"{ports[4]}/{ports[5]}", "--speed", "20"],
            stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 20 * UNIT
            while time.monotonic() < deadline:
                if referee(port, "status").returncode == 0:
                    break
                time.sleep(0.2)
            yield port
        finally:
            proc.terminate()
            proc.wait(10)


def referee(port: int, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "rcll_cli",
            "referee",
            "--port",
            str(port),
            "--timeout",
            str(5 * UNIT),
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=60 * UNIT,
    )


def test_a_referee_drives_the_game(refbox: int) -> None:
    done = referee(refbox, "teams", "--cyan", "Carologistics", "--magenta", "GRIPS")
    assert done.returncode == 0, done.stderr
    assert "cyan Carologistics" in done.stdout and "magenta GRIPS" in done.stdout
    start = referee(refbox, "start")
    assert start.returncode == 0 and start.stdout.startswith("SETUP") and "RUNNING" in start.stdout
    phase = referee(refbox, "phase", "exploration")
    assert phase.returncode == 0 and phase.stdout.startswith("EXPLORATION")
    pause = referee(refbox, "pause")
    assert pause.returncode == 0 and "PAUSED" in pause.stdout
    first = referee(refbox, "status").stdout
    time.sleep(1.0)
    assert referee(refbox, "status").stdout == first  # paused: game time stands still
    assert referee(refbox, "maintenance", "--team", "cyan", "--robot", "1").returncode == 0
    assert referee(refbox, "state", "RUNNING").returncode == 0
    watch = referee(refbox, "watch", "--duration", str(1.5 * UNIT), "--all")
    assert "EXPLORATION" in watch.stdout and "llsf_msgs.ExplorationInfo" not in watch.stdout
    assert "llsf_msgs.MachineInfo" in watch.stdout


def test_no_refbox_gives_a_clear_error(tmp_path: Path) -> None:
    done = referee(free_tcp_port(), "status")
    assert done.returncode != 0
    assert "no referee box at" in done.stderr
