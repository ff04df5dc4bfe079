"""The example team-link robot (examples/team_robot.py, written only from docs/team-link.md
and docs/robot-link.md) plays an exploration: three of them as processes under the real
teamserver, emulator and simulator (``rcll match --agent-module examples.team_robot``). They do
not read lamps, so the most they can score is every own machine's zone: 6 x 3 points, with no
wrong report; the test asks for exactly that (about 60 s of wall time)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from match_runner.match.match import Match
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.match.summary import summary_table
from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.timeout(400 * UNIT),
    pytest.mark.asyncio(loop_factories=["asyncio"]),
]
ZONE_POINTS = 3  # per correct zone (the referee box's exploration scoring)


async def test_three_example_robots_report_every_machines_zone_and_nothing_wrong(
    tmp_path: Path,
) -> None:
    settings = MatchSettings(
        run_dir=tmp_path / "run",
        teams=(TeamEntry("Carologistics", "cyan", robots=3),),
        seed=1,
        speed=2.0,  # the example does not do lockstep; twice real time keeps the test short
        phases=("exploration",),
        exploration_time=100.0,  # all six were reported by 35 to 45 game s in runs here
        ports=Ports.offset(free_port_base()),
        agent_module="examples.team_robot",
        startup_timeout=60 * UNIT,
    )
    summary = await Match(settings).play()
    print(summary_table(summary))
    assert summary["played"], summary["stopped_because"]
    assert all(code == 0 for code in summary["exit_codes"].values()), summary["exit_codes"]
    ex = summary["teams"]["cyan"]["exploration"]
    print(json.dumps({"wall_seconds": summary["wall_seconds"], **ex}))
    assert (ex["Zr"], ex["Zw"], ex["Lr"] + ex["Lw"]) == (6, 0, 0)
    assert ex["refbox_points"] == 6 * ZONE_POINTS
