"""``rcll match --refbox HOST:PORT --referee-only`` (docker-compose.yml's referee service)
against a running emulator on its own clock, without robots: the runner starts nothing, names
the team, starts and ends the game, and writes the summary from the emulator's report once it
is there, and the same figures from what it saw over TCP."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from match_runner.match.match import Match, MatchError
from match_runner.match.observed_summary import observed_summary
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.processes.child import Child, start_child
from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

pytestmark = [
    pytest.mark.network,
    pytest.mark.timeout(120 * UNIT),
    pytest.mark.asyncio(loop_factories=["asyncio"]),
]


def _emulator(run: Path, ports: Ports) -> Child:
    p = ports
    return Child(
        "refbox",
        [sys.executable, "-m", "refbox_emulator", "--tcp-port", str(p.refbox_tcp),
         "--public", f"{p.public[0]}/{p.public[1]}", "--cyan", f"{p.cyan[0]}/{p.cyan[1]}",
         "--magenta", f"{p.magenta[0]}/{p.magenta[1]}", "--host", "127.255.255.255",
         "--machines", "internal", "--speed", "10", "--seed", "3",
         "--report", str(run / "refbox-report.json"), "--log-file", str(run / "refbox.log.jsonl")],
        run / "refbox.out",
    )  # fmt: skip


async def test_the_referee_alone_plays_a_running_referee_box_and_summarises_it(
    tmp_path: Path,
) -> None:
    ports = Ports.offset(free_port_base())
    run = tmp_path / "match"
    run.mkdir()
    # an older game's report, left in the folder: not this game's
    (run / "refbox-report.json").write_text(json.dumps({"phase": "POST_GAME", "old": True}))
    emulator = _emulator(run, ports)
    await start_child(emulator, run / "refbox.log.jsonl", "refbox started", 30 * UNIT, ports)
    settings = MatchSettings(
        run_dir=run, teams=(TeamEntry("Carologistics", "cyan", robots=0),),
        phases=("exploration",), exploration_time=20.0, ports=ports,
        refbox=("127.0.0.1", ports.refbox_tcp), referee_only=True,
        refbox_report=run / "refbox-report.json", startup_timeout=30 * UNIT,
    )  # fmt: skip
    try:
        game = Match(settings)
        assert game.children == []  # it starts nothing
        summary = await game.play()
        # a second game on the same referee box is refused: it has played already
        with pytest.raises(MatchError, match="not PRE_GAME: restart it"):
            await Match(settings).play()
    finally:
        await emulator.stop()
    print(json.dumps(summary["teams"]))
    assert summary["played"] and summary["exit_codes"] == {}
    assert summary["source"] == "referee box report" and "old" not in json.dumps(summary)
    assert summary["game"]["phase"] == "POST_GAME"
    report = json.loads((run / "refbox-report.json").read_text())
    assert report["teams"]["CYAN"] == "Carologistics"
    seen = observed_summary(settings, game.referee.view, game.referee.record, {}, {})
    assert seen["teams"]["cyan"]["points"] == summary["teams"]["cyan"]["points"] == 0
    assert seen["teams"]["cyan"]["points_by_phase"] == {"exploration": 0}
    assert 20.0 <= seen["game"]["game_time"] < 30.0


async def test_without_a_referee_box_the_referee_alone_fails_in_one_line(tmp_path: Path) -> None:
    ports = Ports.offset(free_port_base())
    settings = MatchSettings(
        run_dir=tmp_path, ports=ports, refbox=("127.0.0.1", ports.refbox_tcp),
        referee_only=True, startup_timeout=1.0,
    )  # fmt: skip
    with pytest.raises(MatchError, match=f"no referee box answers at 127.0.0.1:{ports.refbox_tcp}"):
        await Match(settings).play()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert not summary["played"] and summary["source"] == "referee box TCP"
