"""End to end with the real programs: ``rcll match``'s runner starts the referee-box emulator, the
simulator, a teamserver and three robot agents (``python -m robot_agent``) as processes, and plays
as the referee. Lockstep and seeded: the world waits for every robot (the teamserver, outside the
barrier, still decides in its own wall-clock rounds, so the figures vary a little from run to run
and the checks are bounds). The verdicts are what a user relies on (machines reported and scored;
a product chosen from the orders, built and delivered for points); each test prints its figures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from match_runner.match import Match
from match_runner.match_settings import MatchSettings, Phase, TeamEntry
from match_runner.match_summary import summary_table
from match_runner.sim_env import Ports
from tests.conftest import UNIT
from tests.e2e.test_sim_environment import free_port_base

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
