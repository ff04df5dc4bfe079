"""The robustness drills with the real programs (``rcll drill``'s ``run_drill``): lockstep, fixture
F16, one team of three robots. The drills of one phase selection share one baseline match (the
same seeded match without a fault). Each test prints its drill table row; the verdicts are the
drills' checks (docs/robustness.md). The robot crash in production is the same fault and checks
as in exploration, later in the game; it is run by ``rcll drill robot-crash-production``, not
here, to keep CI short. The referee-box restart, the cut simulator link and the slow robot link
share the exploration baseline too."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any

import pytest

from match_runner.drills.rows import table
from match_runner.drills.run import run_drill
from match_runner.drills.specs import DRILLS
from match_runner.match.match import Match
from match_runner.match.settings import MatchSettings, Phase, TeamEntry
from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(1200 * UNIT)]
ROOT = Path(__file__).resolve().parents[2]
EXPLORATION, PRODUCTION = 150.0, 120.0


def _settings(run_dir: Path, phases: tuple[Phase, ...]) -> MatchSettings:
    return MatchSettings(
        run_dir=run_dir,
        teams=(TeamEntry("Carologistics", "cyan", robots=3),),
        fixture=ROOT / "refbox_emulator" / "fixtures" / "f16.yaml",
        lockstep=True,
        phases=phases,
        exploration_time=EXPLORATION,
        production_time=PRODUCTION if "production" in phases else None,
        ports=Ports.offset(free_port_base()),
        startup_timeout=60 * UNIT,
    )


def _baseline(root: Path, phases: tuple[Phase, ...]) -> dict[str, Any]:
    summary = asyncio.run(Match(_settings(root / "baseline", phases)).play())
    assert summary["played"], summary["stopped_because"]
    return summary


@pytest.fixture(scope="module")
def exploration_baseline(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    return _baseline(tmp_path_factory.mktemp("drills-exploration"), ("exploration",))


@pytest.fixture(scope="module")
def production_baseline(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    return _baseline(tmp_path_factory.mktemp("drills-production"), ("exploration", "production"))


def _drill(name: str, run_dir: Path, baseline: dict[str, Any]) -> dict[str, Any]:
    spec = DRILLS[name]
    phases: tuple[Phase, ...] = (
        ("exploration",) if spec.phase == "exploration" else ("exploration", "production")
    )
    settings = _settings(run_dir, phases)
    row = asyncio.run(run_drill(spec, settings, baseline=baseline))
    print()
    print(table([row]))
    print(json.dumps(row, indent=1))
    failed = [check for check, ok in row["checks"].items() if not ok]
    assert not failed, f"{name}: {failed}"
    return row


def test_robot_crash_mid_exploration(tmp_path: Path, exploration_baseline: dict[str, Any]) -> None:
    row = _drill("robot-crash", tmp_path, exploration_baseline)
    assert row["when"] is not None and row["restarted"] is not None


def test_teamserver_crash_mid_exploration(
    tmp_path: Path, exploration_baseline: dict[str, Any]
) -> None:
    row = _drill("teamserver-crash", tmp_path, exploration_baseline)
    assert row["resumed"]


def test_lossy_team_channel(tmp_path: Path, production_baseline: dict[str, Any]) -> None:
    row = _drill("lossy-channel", tmp_path, production_baseline)
    dropped = sum(r["dropped"] for r in row["relays"].values())
    received = sum(r["received"] for r in row["relays"].values())
    assert 0.15 < dropped / received < 0.25  # the seeded 20 %, each way


def test_refbox_restart_mid_exploration(
    tmp_path: Path, exploration_baseline: dict[str, Any]
) -> None:
    row = _drill("refbox-restart", tmp_path, exploration_baseline)
    assert row["restored"] is not None and "SetGamePhase" in row["restored"]
    assert set(row["links_back"]) == {"simulator", "referee", "robot beacons"}


def test_refbox_link_loss_mid_exploration(
    tmp_path: Path, exploration_baseline: dict[str, Any]
) -> None:
    row = _drill("refbox-link-loss", tmp_path, exploration_baseline)
    assert row["when"] is not None and row["recovery"] is not None


def test_slow_robot_link(tmp_path: Path, exploration_baseline: dict[str, Any]) -> None:
    row = _drill("slow-robot-link", tmp_path, exploration_baseline)
    assert row["tasks"]["succeeded"] + row["tasks"]["failed"] > 0
