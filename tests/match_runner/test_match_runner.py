"""``rcll match`` through real processes on loopback: the referee-box emulator, the simulator,
the teamservers, and robots played by the scripted stand-in (tests/support/scripted_agent.py:
the agent's command line, perfect sensors read from fixture F16, a robot of the simulator).
What is checked is the runner's job: start order, referee, progress, summary and folder, and
that every process it started is gone afterwards, also when one dies or the runner is stopped.
Exact figures only in lockstep; the paced runs assert what holds at any machine load."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from match_runner.match.match import Match, MatchError
from match_runner.match.progress import MatchProgress
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "refbox_emulator" / "fixtures" / "f16.yaml"
STAND_IN = "tests.support.scripted_agent"
pytestmark = [pytest.mark.network, pytest.mark.timeout(300 * UNIT)]
ON_ASYNCIO = pytest.mark.asyncio(loop_factories=["asyncio"])  # one loop: these start processes


@pytest.fixture(autouse=True)
def _stand_in_fixture(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RCLL_SCRIPTED_FIXTURE", str(FIXTURE))
    monkeypatch.setenv("PYTHONPATH", str(ROOT))


def _settings(run_dir: Path, **changes: object) -> MatchSettings:
    values: dict[str, object] = {
        "run_dir": run_dir,
        "teams": (TeamEntry("Carologistics", "cyan"), TeamEntry("GRIPS", "magenta", key="gk")),
        "fixture": FIXTURE,
        "lockstep": True,
        "phases": ("exploration",),
        "exploration_time": 40.0,
        "ports": Ports.offset(free_port_base()),
        "agent_module": STAND_IN,
        "startup_timeout": 60 * UNIT,
    }
    values.update(changes)
    return MatchSettings(**values)  # type: ignore[arg-type]


@ON_ASYNCIO
async def test_a_lockstep_exploration_of_two_teams_scores_48_each_and_leaves_its_folder(
    tmp_path: Path,
) -> None:
    seen: list[str] = []
    settings = _settings(tmp_path / "run")
    summary = await Match(settings, on_progress=lambda p: seen.append(p.text())).play()
    print(json.dumps(summary["teams"], indent=1))
    assert summary["played"] and summary["stopped_because"] == "game over"
    assert all(code == 0 for code in summary["exit_codes"].values()), summary["exit_codes"]
    assert len(summary["exit_codes"]) == 2 + 2 + 6  # refbox, simulator, teamservers, agents
    for color in ("cyan", "magenta"):
        team = summary["teams"][color]
        ex = team["exploration"]
        assert team["points"] == team["points_by_phase"]["exploration"] == 48
        assert (ex["Zr"], ex["Zw"], ex["Lr"], ex["Lw"], ex["P"]) == (6, 0, 6, 0, 48)
        assert ex["acc_Z"] == ex["acc_L"] == 1.0
        assert 0 < ex["all_reported_at"] <= 40.0
    run = settings.run_dir
    for name in ["refbox-report.json", "field.png", "summary.json", "refbox.log.jsonl",
                 "simulator.log.jsonl", "teamserver-cyan.sqlite", "teamserver-magenta.log.jsonl",
                 "agent-cyan-1.out", "agent-magenta-3.out"]:  # fmt: skip
        assert (run / name).exists(), name
    assert json.loads((run / "summary.json").read_text())["teams"]["cyan"]["points"] == 48
    # progress: the game as the referee box told it, the robots as their teamserver did
    assert any("EXPLORATION" in s and "6/6 reported" in s for s in seen)
    assert any("cyan    R2  " in s and "explore" in s for s in seen)


@ON_ASYNCIO
async def test_a_child_that_dies_stops_the_match_naming_it(tmp_path: Path) -> None:
    settings = _settings(tmp_path / "run", lockstep=False, speed=1.0, teams=settings_one())
    killed: list[str] = []

    def progress(view: MatchProgress) -> None:
        if not killed and view.view.phase == "EXPLORATION":
            victim = game.teamservers["cyan"]
            assert victim.process is not None
            victim.process.send_signal(signal.SIGKILL)
            killed.append(victim.name)

    game = Match(settings, on_progress=progress)
    with pytest.raises(MatchError, match="teamserver-cyan exited with code -9"):
        await game.play()
    assert killed and all(not c.running for c in game.children)
    summary = json.loads((settings.run_dir / "summary.json").read_text())
    assert not summary["played"] and "teamserver-cyan" in summary["stopped_because"]


def settings_one() -> tuple[TeamEntry, ...]:
    return (TeamEntry("Carologistics", "cyan", robots=1),)


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "match_runner", "match", *args]


def test_a_missing_agent_program_fails_at_once_with_a_clear_message(tmp_path: Path) -> None:
    started = time.monotonic()
    for module, says in [
        ("no_such_agent_xyz", "'no_such_agent_xyz' is not installed"),
        ("field_model", "has no __main__.py"),
    ]:
        done = subprocess.run(
            _cli("--agent-module", module, "--run-dir", str(tmp_path / module)),
            capture_output=True, text=True, timeout=60 * UNIT, cwd=ROOT,
        )  # fmt: skip
        assert done.returncode == 1, done.stderr
        assert says in done.stderr and "could not be played" in done.stderr
        assert not (tmp_path / module / "refbox.out").exists()  # nothing was started
    assert time.monotonic() - started < 30 * UNIT
    bad = subprocess.run(_cli("--phases", "setup"), capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "phases" in bad.stderr


def test_ctrl_c_stops_every_process_and_exits_non_zero(tmp_path: Path) -> None:
    run = tmp_path / "run"
    cmd = _cli("--robots", "0", "--speed", "1", "--run-dir", str(run),
               "--port-base", str(free_port_base()))  # fmt: skip
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT,
        env=dict(os.environ), start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 60 * UNIT
    log = run / "refbox.log.jsonl"
    while not (log.exists() and "EXPLORATION" in log.read_text()):
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to the whole foreground group
    out, _ = proc.communicate(timeout=60 * UNIT)
    assert proc.returncode == 130, out
    summary = json.loads((run / "summary.json").read_text())
    assert summary["stopped_because"] == "interrupted" and not summary["played"]
    # each child was stopped by the runner, in order, and ended cleanly
    assert all(code == 0 for code in summary["exit_codes"].values()), summary["exit_codes"]
    assert "match folder:" in out


@ON_ASYNCIO
async def test_robots_not_attached_in_time_fail_the_start(tmp_path: Path) -> None:
    settings = _settings(
        tmp_path / "run", agent_module="tests.support.silent_agent",
        teams=settings_one(), lockstep=False, attach_timeout=3.0,
    )  # fmt: skip
    game = Match(settings)
    with pytest.raises(MatchError, match=r"robots not attached .*'cyan': \[1\]"):
        await game.play()
    assert all(not c.running for c in game.children)
