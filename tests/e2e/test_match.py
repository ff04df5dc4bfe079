"""End to end with the real programs: ``rcll match``'s runner starts the referee-box emulator, the
simulator, a teamserver and three robot agents (``python -m robot_agent``) as processes, and plays
as the referee. Lockstep and seeded: the world waits for every robot (the teamserver, outside the
barrier, still decides in its own wall-clock rounds, so the figures vary a little from run to run
and the checks are bounds). The verdicts are what a user relies on (machines reported and scored;
a product chosen from the orders, built and delivered for points); each test prints its figures."""

from __future__ import annotations

import asyncio
import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from match_runner.match.criteria import exploration_criteria
from match_runner.match.match import Match
from match_runner.match.settings import MatchSettings, Phase, TeamEntry
from match_runner.match.summary import summary_table
from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.timeout(600 * UNIT),
    pytest.mark.asyncio(loop_factories=["asyncio"]),
]
ROOT = Path(__file__).resolve().parents[2]


async def _play(run_dir: Path, phases: tuple[Phase, ...], **changes: Any) -> dict[str, Any]:
    settings = MatchSettings(
        run_dir=run_dir,
        teams=(TeamEntry("Carologistics", "cyan", robots=3),),
        lockstep=True,
        phases=phases,
        ports=Ports.offset(free_port_base()),
        startup_timeout=60 * UNIT,
        **changes,
    )
    summary = await Match(settings).play()
    print()
    print(summary_table(summary))
    assert summary["played"], summary["stopped_because"]
    assert all(code == 0 for code in summary["exit_codes"].values()), summary["exit_codes"]
    return summary


async def test_a_seeded_exploration_with_three_robots_reports_machines_and_scores(
    tmp_path: Path,
) -> None:
    summary = await _play(tmp_path / "run", ("exploration",), seed=1, exploration_time=60.0)
    team = summary["teams"]["cyan"]
    ex = team["exploration"]
    print(json.dumps({"wall_seconds": summary["wall_seconds"], **ex}))
    # machines found by the robots' own sensors, reported and scored; not exact figures: the
    # teamserver is outside the lockstep barrier (three runs here: 19, 17 and 14 points)
    assert ex["Rz"] >= 2 and ex["Zr"] >= 1
    assert team["points_by_phase"]["exploration"] > 0
    assert team["points"] == ex["refbox_points"] == max(ex["P"], 0)


async def test_a_production_run_builds_and_delivers_a_product_chosen_from_the_orders(
    tmp_path: Path,
) -> None:
    # exploration first: the robots' own sensors find the machines they then work at
    summary = await _play(
        tmp_path / "run",
        ("exploration", "production"),
        fixture=ROOT / "refbox_emulator" / "fixtures" / "f16.yaml",
        exploration_time=120.0,
        production_time=600.0,
        end_after_deliveries=1,
    )
    team = summary["teams"]["cyan"]
    print(json.dumps({"wall_seconds": summary["wall_seconds"], "game": summary["game"], **team}))
    assert team["products_delivered"] >= 1 and team["points_by_phase"]["production"] > 0
    built = [o for o in summary["orders"] if o["teams"].get("cyan", {}).get("deliveries")]
    order = built[0]
    assert order["product"] is not None  # an order the team learnt from OrderInfo
    steps = order["teams"]["cyan"]["steps_done"]
    assert "base" in steps and "capping" in steps and "deliver" in steps
    assert any(d["points"] > 0 for d in order["teams"]["cyan"]["deliveries"])


async def test_a_production_against_the_real_2016_1_behaviour_is_counted_once(
    tmp_path: Path,
) -> None:
    """The emulator as the real 2016-1 refbox behaves (``--behave real-2016-1``: rule cycles of
    40 wall ms that handle a machine message again for every extra clock-moving sync, GameState
    once per wall second, verdicts only in EXPLORATION). The simulator's re-fire guard keeps
    every machine message alone with one sync in its cycle, and the teamserver's clock learns
    the GameState period: nothing is handled twice, no live robot is taken away, and the summary
    still counts the exploration verdicts."""
    run = tmp_path / "run"
    summary = await _play(
        run,
        ("exploration", "production"),
        fixture=ROOT / "refbox_emulator" / "fixtures" / "f16.yaml",
        exploration_time=120.0,
        production_time=600.0,
        end_after_deliveries=1,
        refbox_behaviour="real-2016-1",
    )
    team = summary["teams"]["cyan"]
    report = json.loads((run / "refbox-report.json").read_text())
    print(json.dumps({"wall_seconds": summary["wall_seconds"], "refired": report["refired"]}))
    assert report["behaviour"] == "real-2016-1"
    assert report["refired"] == 0  # no machine message shared a cycle with two syncs
    assert team["products_delivered"] >= 1 and team["points_by_phase"]["production"] > 0
    assert team["points"] == report["score"]["CYAN"]
    judged = exploration_criteria(report, "CYAN").to_dict()
    ex = team["exploration"]
    assert ex["Zr"] + ex["Lr"] > 0  # verdicts kept from EXPLORATION, not wiped by PRODUCTION
    assert {k: ex[k] for k in ("Zr", "Zw", "Lr", "Lw")} == {
        k: judged[k] for k in ("Zr", "Zw", "Lr", "Lw")
    }
    assert summary["robots_lost_while_playing"] == {"cyan": 0}


def _other_port_base(taken: int) -> int:
    """A free port base whose ports (base .. base+21) do not meet ``taken``'s."""
    for _ in range(50):
        base = free_port_base()
        if abs(base - taken) >= 40:
            return base
    raise RuntimeError("no second free port base")


async def _match_against_emulator(
    tmp_path: Path, host: str, emulator_args: list[str], match_args: list[str]
) -> tuple[Ports, Path, int | None, str, str, float]:
    """Our emulator as an external referee box (its own process and port base, peers on
    ``host``, ``--behave real-2016-1``) and ``rcll match --refbox`` against it; returns the
    emulator's ports, its folder, the runner's exit code, stdout, stderr and wall time."""
    refbox_base = free_port_base()
    p = Ports.offset(refbox_base)
    refbox_dir = tmp_path / "refbox"
    refbox_dir.mkdir()
    emulator = subprocess.Popen(
        [sys.executable, "-m", "refbox_emulator", "--tcp-port", str(p.refbox_tcp),
         "--public", f"{p.public[0]}/{p.public[1]}", "--cyan", f"{p.cyan[0]}/{p.cyan[1]}",
         "--magenta", f"{p.magenta[0]}/{p.magenta[1]}", "--host", host,
         "--behave", "real-2016-1", "--machines", "simulator", "--seed", "1",
         "--log-file", str(refbox_dir / "refbox.log.jsonl"), *emulator_args],
        stdout=(refbox_dir / "refbox.out").open("wb"), stderr=subprocess.STDOUT,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 30 * UNIT
        log = refbox_dir / "refbox.log.jsonl"
        while not (log.exists() and "refbox started" in log.read_text()):
            assert emulator.poll() is None and time.monotonic() < deadline, "emulator down"
            await asyncio.sleep(0.1)
        started = time.monotonic()
        runner = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "match_runner", "match",
             "--refbox", f"127.0.0.1:{p.refbox_tcp}",
             "--refbox-public", f"{p.public[0]}/{p.public[1]}",
             "--refbox-cyan", f"{p.cyan[0]}/{p.cyan[1]}",
             "--refbox-magenta", f"{p.magenta[0]}/{p.magenta[1]}",
             "--port-base", str(_other_port_base(refbox_base)),
             "--teams", "1", "--robots", "3", "--seed", "1",
             "--startup-timeout", str(60 * UNIT), *match_args,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
        )  # fmt: skip
        out, err = (x.decode() for x in await asyncio.wait_for(runner.communicate(), 300 * UNIT))
        wall = time.monotonic() - started
    finally:
        emulator.send_signal(signal.SIGINT)
        emulator.wait(30 * UNIT)
    return p, refbox_dir, runner.returncode, out, err, wall


async def test_a_match_against_an_external_referee_box_uses_only_what_a_real_one_offers(
    tmp_path: Path,
) -> None:
    """``rcll match --refbox`` against our emulator in a real refbox's role (its own process,
    port base and channels, its own clock until the simulator's sync comes; ``--behave
    real-2016-1``: no echo, no pushed MachineInfo, rule cycles, GameState per wall second,
    verdicts only in EXPLORATION): the runner starts no emulator, names the team over TCP, and
    builds the summary from what it saw there. Paced at 3x, exploration and a short production:
    checks are on what does not depend on load, plus the equality of the observed summary with
    the report this emulator writes (the same game seen twice, the verdicts as they stood when
    EXPLORATION ended)."""
    run = tmp_path / "match"
    p, refbox_dir, code, out, err, wall = await _match_against_emulator(
        tmp_path,
        "127.255.255.255",
        ["--team-key", "Carologistics=randomkey",
         "--report", str(tmp_path / "refbox" / "report.json")],
        ["--speed", "3", "--phases", "exploration,production", "--exploration-time", "45",
         "--production-time", "30", "--run-dir", str(run)],
    )  # fmt: skip
    print(out[-3000:], err[-3000:], f"wall {wall:.1f} s", sep="\n")
    assert code == 0, err[-2000:]
    summary = json.loads((run / "summary.json").read_text())
    report = json.loads((refbox_dir / "report.json").read_text())
    assert summary["played"] and summary["source"] == "referee box TCP"
    assert summary["not_available"] and summary["refbox"] == f"127.0.0.1:{p.refbox_tcp}"
    assert "refbox" not in summary["exit_codes"]  # no emulator of its own
    assert not (run / "refbox.out").exists() and not (run / "refbox-report.json").exists()
    # a child that died during the match would have stopped it (not played); at the end, one
    # that takes longer than the runner's stop bound on a loaded machine is killed (-9)
    stopped = {0, -signal.SIGKILL}
    assert set(summary["exit_codes"].values()) <= stopped, summary["exit_codes"]
    assert len(summary["exit_codes"]) == 1 + 1 + 3  # simulator, teamserver, agents
    assert report["teams"]["CYAN"] == "Carologistics"  # named by the runner over TCP
    assert report["phase"] == "POST_GAME"
    team = summary["teams"]["cyan"]
    ex = team["exploration"]
    print(json.dumps({"points": team["points"], **ex}))
    assert ex["Rz"] + ex["Rl"] > 0  # machines reported and judged by the external refbox
    # what the runner saw over TCP is what the referee box recorded, exactly
    judged = exploration_criteria(report, "CYAN").to_dict()
    assert team["points"] == report["score"]["CYAN"]
    assert team["points_by_phase"]["exploration"] == report["phase_totals"]["CYAN"]["EXPLORATION"]
    assert report["refired"] == 0
    assert summary["robots_lost_while_playing"] == {"cyan": 0}
    assert {k: ex[k] for k in ("Zr", "Zw", "Lr", "Lw")} == {
        k: judged[k] for k in ("Zr", "Zw", "Lr", "Lw")
    }


async def test_a_team_deaf_to_a_unicast_referee_box_fails_the_match_with_the_cause(
    tmp_path: Path,
) -> None:
    """The real refbox's shipped peers send to 127.0.0.1: on one host only one of the sockets
    bound to a channel's port gets a unicast datagram (the agents', bound after the
    teamserver's), so the teamserver is deaf. The runner ends the match with exit 1 and says so
    instead of playing a game of zeros."""
    _, _, code, out, err, _ = await _match_against_emulator(
        tmp_path,
        "127.0.0.1",
        [],
        ["--refbox-udp-host", "127.0.0.1", "--lockstep", "--phases", "exploration",
         "--exploration-time", "60", "--run-dir", str(tmp_path / "match")],
    )  # fmt: skip
    print(out[-1500:], err[-1500:], sep="\n")
    assert code == 1, err[-2000:]
    assert "hears" in err and "unicast" in err and "Carologistics (cyan)" in err
