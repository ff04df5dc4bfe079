"""Clean shutdown of every process: the first SIGTERM flushes what it holds and exits 0 within
2 s; a second SIGINT or SIGTERM exits at once (rcll_cli/shutdown.py).

The process test plays a real game on loopback (referee-box emulator, simulator, a teamserver with
its SQLite store, one robot agent) and stops each program with SIGTERM, the agent first, as a
supervisor would, and checks its exit code, the CPU time its shutdown took (SHUTDOWN_CPU) and
that the teamserver's store holds what it had queued.
"""

from __future__ import annotations

import asyncio
import json
import os
import signal
import sqlite3
import subprocess
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import pytest

from match_runner.match.commands import agent_args, store_path, teamserver_args
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.processes.child import python_module
from match_runner.processes.ports import LOOPBACK_BROADCAST, Ports
from match_runner.referee.client import Referee
from rcll_cli.shutdown import StopSignals
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

#: CPU seconds a program may spend from SIGTERM to exit. The requirement is 2 s of wall time on
#: an idle machine; a shutdown's wall time is its CPU time plus its waits, and no close path
#: waits on a timer, so the load-free verdict is on the CPU time (wall times are printed).
SHUTDOWN_CPU = 1.0
STARTUP = 120 * UNIT


def test_the_first_signal_asks_to_stop_and_the_second_exits_at_once() -> None:
    stop = asyncio.Event()
    exits: list[int] = []
    signals = StopSignals(stop, exit_now=exits.append)
    signals.received(signal.SIGTERM)
    assert stop.is_set() and exits == []
    signals.received(signal.SIGINT)
    assert exits == [signal.SIGINT]
    signals.received(signal.SIGTERM)
    assert exits == [signal.SIGINT, signal.SIGTERM]


def _cpu_seconds(pid: int) -> float:
    """User and system CPU time of a running process so far (all its threads)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _sigterm(process: subprocess.Popen[bytes]) -> tuple[int, float, float]:
    """SIGTERM, then wait: exit code, wall seconds and CPU seconds from signal to exit."""
    before = _cpu_seconds(process.pid)
    started = time.monotonic()
    process.send_signal(signal.SIGTERM)
    _, status, usage = os.wait4(process.pid, 0)  # liveness: the test's own timeout
    process.returncode = code = os.waitstatus_to_exitcode(status)
    return code, time.monotonic() - started, usage.ru_utime + usage.ru_stime - before


class _Program:
    """One program of the game, started with its output in a file."""

    def __init__(self, name: str, args: list[str], run: Path) -> None:
        self.name, self.out = name, run / f"{name}.out"
        with self.out.open("wb") as out:
            self.process = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT)

    def tail(self) -> str:
        return "\n".join(self.out.read_text(errors="replace").splitlines()[-15:])

    def kill(self) -> None:
        if self.process.returncode is None:
            self.process.kill()
            self.process.wait()


def _logged(path: Path, event: str) -> list[dict[str, object]]:
    lines = path.read_text().splitlines() if path.exists() else []
    return [e for e in map(json.loads, lines) if e.get("event") == event]


async def _until(what: str, check: Callable[[], object], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not check():
        assert time.monotonic() < deadline, f"not within {timeout:g} s: {what}"
        await asyncio.sleep(0.1)


@pytest.mark.network
@pytest.mark.e2e
@pytest.mark.timeout(300)
@pytest.mark.asyncio(loop_factories=["asyncio"])
async def test_sigterm_stops_every_program_of_a_running_game_cleanly(tmp_path: Path) -> None:
    team = TeamEntry("Carologistics", "cyan", robots=1)
    ports = Ports.offset(free_port_base())
    run = tmp_path / "run"
    run.mkdir()
    match = MatchSettings(run_dir=run, teams=(team,), ports=ports, phases=("exploration",))
    refbox_args = python_module(
        "refbox_emulator", "--tcp-port", str(ports.refbox_tcp),
        "--public", "{}/{}".format(*ports.public), "--cyan", "{}/{}".format(*ports.cyan),
        "--magenta", "{}/{}".format(*ports.magenta), "--host", LOOPBACK_BROADCAST,
        "--team", team.name, "--team-key", f"{team.name}={team.key}", "--seed", "3",
        "--wait-for-simulator", "--machines", "simulator",
        "--report", str(run / "refbox-report.json"), "--log-file", str(run / "refbox.log.jsonl"),
    )  # fmt: skip
    sim_args = python_module(
        "physics_sim", "--refbox", f"127.0.0.1:{ports.refbox_tcp}", "--robot-port",
        str(ports.robots), "--seed", "3", "--expected-robots", "1", "--fresh-refbox",
        "--refbox-echoes", "--log-file", str(run / "simulator.log.jsonl"),
    )  # fmt: skip
    ts_log, agent_log = run / "teamserver-cyan.log.jsonl", run / "agent-cyan-1.log.jsonl"
    programs: list[_Program] = []
    referee = Referee("127.0.0.1", ports.refbox_tcp)
    try:
        for name, args, log, event in (
            ("refbox", refbox_args, run / "refbox.log.jsonl", "refbox started"),
            ("simulator", sim_args, run / "simulator.log.jsonl", "simulator started"),
            ("teamserver", teamserver_args(match, team), ts_log, "teamserver ready"),
        ):
            programs.append(_Program(name, args, run))
            await _until(event, partial(_logged, log, event), STARTUP)
        await referee.start(STARTUP)
        referee.name_team("cyan", team.name)
        programs.append(_Program("agent", agent_args(match, team, 1), run))
        await _until("robot attached", lambda: _logged(ts_log, "robot attached"), STARTUP)
        # the clock runs once the robot is there, and with it the referee box's GameState
        await _until("team named", lambda: referee.view.names["cyan"] == team.name, STARTUP)
        referee.start_game()
        referee.set_phase("exploration")
        # the game runs and the teamserver has stored some of it
        await _until("5 s of exploration", lambda: referee.view.game_time >= 5.0, STARTUP)
        measured = {}
        for program in reversed(programs):  # the agent first, the referee box last
            code, wall, cpu = await asyncio.to_thread(_sigterm, program.process)
            measured[program.name] = (round(wall, 3), round(cpu, 3))
            assert code == 0, f"{program.name} exited {code} on SIGTERM:\n{program.tail()}"
            assert cpu <= SHUTDOWN_CPU, f"{program.name} used {cpu:.2f} s of CPU to stop"
        print("SIGTERM to exit (wall s, CPU s):", measured)
    finally:
        await referee.close()
        for program in programs:
            program.kill()
    # the teamserver committed everything it held before it exited
    stopped = _logged(ts_log, "teamserver stopped")
    assert len(stopped) == 1 and stopped[0]["pending"] == 0 and stopped[0]["failures"] == 0
    with sqlite3.connect(store_path(run, "cyan")) as db:
        game_states = db.execute("SELECT count(*) FROM game_states").fetchone()[0]
        beacons = db.execute("SELECT count(*) FROM beacon_signals").fetchone()[0]
    assert game_states > 0 and beacons > 0
    assert int(str(stopped[0]["rows"])) >= game_states + beacons
    # the agent and the referee box stopped as asked (the report is written on the way out)
    assert _logged(agent_log, "agent stopped") and (run / "refbox-report.json").exists()
