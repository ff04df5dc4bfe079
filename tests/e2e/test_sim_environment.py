"""End to end: the emulator and the simulator started by the runner as real processes, the
example robot client and a referee on loopback, fixture F16.

Exploration: the simulator's lamps show the patterns the emulator assigned, the robot's camera
sees C-BS's pattern, and the report built from what it saw scores in GameState. Production: a C0
product (base from the BS, grey cap mounted at CS1 after feeding its shelf base and throwing
the decapped base away) delivered in its window scores as spec section 5.8 says.
The same game at 10x, in lockstep and in real time gives the same points and the same machine
state history; two lockstep games are identical to the last game time, and a paced game's
times differ from lockstep's only as its clock mode allows (tests/support/timing.py: robot-caused
transitions by the simulator's lead over the robot, every other one by the same duration after
its cause), however loaded the machine. And the simulator does not need the
emulator's extensions of its link: with them off (as against a real 2016 refbox) the 10x game
still makes the same points.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any

import pytest

from examples.c0_scenario import ROBOT_LEAD_STEPS, Outcome, run_demo
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base
from tests.support.timing import allowed_earliness, allowed_lateness, compare_times, transitions

#: Liveness bounds (wall seconds), never verdicts: one game of the module's fixture, and the
#: first test's wait for all five games. A loaded or slow machine raises RCLL_TEST_UNIT.
GAME_LIVENESS = 600 * UNIT
MODULE_LIVENESS = 5 * GAME_LIVENESS

# F16 light codes (rules-2016.md 8.0): BS Y, DS R+Y+G, RS1 G+Y, RS2 R, CS1 R+G, CS2 R+Y
F16_LAMPS = {
    "BS": {"YELLOW"},
    "DS": {"RED", "YELLOW", "GREEN"},
    "RS1": {"GREEN", "YELLOW"},
    "RS2": {"RED"},
    "CS1": {"RED", "GREEN"},
    "CS2": {"RED", "YELLOW"},
}
C0_IN_WINDOW = 30  # cap 10 + delivery 20 (spec 5.8)
SPEEDS = {"fast": 10.0, "plain-link": 10.0, "realtime": 1.0}
pytestmark = [pytest.mark.e2e]


async def run_game(mode: str, run_dir: Path) -> tuple[dict[str, Any], Outcome]:
    """``mode``: lockstep, fast (10x), realtime, or plain-link (10x, the emulator's simulator
    link without extensions, as a real refbox's)."""
    speed = SPEEDS.get(mode, 1.0)
    report, outcome = await run_demo(
        run_dir,
        speed,
        lockstep=mode.startswith("lockstep"),
        port_base=free_port_base(),
        show=False,
        sim_link_extensions=mode != "plain-link",
    )
    assert (run_dir / "field.png").stat().st_size > 1000
    assert (run_dir / "refbox.log.jsonl").exists() and (run_dir / "simulator.log.jsonl").exists()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["exit_codes"] == {"refbox": 0, "simulator": 0}
    return report, outcome


def check_game(report: dict[str, Any], outcome: Outcome) -> None:
    # exploration: lamps in the simulator are the emulator's patterns; the camera saw C-BS's
    for name, lamps in outcome.world_lamps.items():
        assert lamps == F16_LAMPS[name[2:]], name
    assert len(outcome.world_lamps) == 12
    assert outcome.seen_lamps == F16_LAMPS["BS"]
    assert outcome.reported == ("C-BS", "BStype01", 9)
    events = [(e["team"], e["phase"], e["points"]) for e in report["point_events"]]
    assert ("CYAN", "EXPLORATION", 5) in events and ("CYAN", "EXPLORATION", 3) in events
    # production: the C0 of order 1 in its window
    production = [e for e in report["point_events"] if e["phase"] == "PRODUCTION"]
    assert sum(e["points"] for e in production) == C0_IN_WINDOW
    assert report["score"] == {"CYAN": 8 + C0_IN_WINDOW, "MAGENTA": 0}
    delivered = [o for o in report["order_history"] if o["team"] == "CYAN"]
    assert delivered and delivered[0]["order"] == 1
    assert outcome.delivered


def assert_same_game(a: dict[str, Any], b: dict[str, Any]) -> None:
    """Same score, same point events, same machine state transitions in the same order."""
    assert a["score"] == b["score"]
    assert [(e["team"], e["phase"], e["points"], e["reason"]) for e in a["point_events"]] == [
        (e["team"], e["phase"], e["points"], e["reason"]) for e in b["point_events"]
    ]
    assert [h[:3] for h in transitions(a)] == [h[:3] for h in transitions(b)]


def assert_times_allowed(
    lockstep: dict[str, Any], paced: tuple[dict[str, Any], Outcome], speed: float
) -> None:
    """Robot-caused transitions within what the robot lead bound allows; every other one
    after the same duration as in lockstep (tests/support/timing.py)."""
    report, _outcome = paced
    a, b = transitions(lockstep), transitions(report)
    worst = max((abs(x[3] - y[3]) for x, y in zip(a, b, strict=True)), default=0.0)
    # how far the referee box's clock may have lagged the simulator's, measured in this run
    refbox_lag = speed * report["loop_lag"]["bound"]
    print(
        f"{speed:g}x with a robot lead of {ROBOT_LEAD_STEPS} steps and a referee-box loop lag "
        f"of at most {report['loop_lag']['bound'] * 1000:.1f} ms: robot-caused times may be "
        f"{allowed_earliness(refbox_lag):.3f} s earlier to "
        f"{allowed_lateness(ROBOT_LEAD_STEPS):.3f} s later than in lockstep; largest "
        f"difference {worst:.3f} s"
    )
    assert compare_times(a, b, ROBOT_LEAD_STEPS, refbox_lag) == []


@pytest.fixture(scope="module")
def games(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[dict[str, Any], Outcome]]:
    """One game per clock mode, played once for the tests of this module."""
    results = {}
    for mode in ("lockstep", "lockstep-again", "fast", "realtime", "plain-link"):
        run_dir = tmp_path_factory.mktemp(f"run-{mode}")
        results[mode] = asyncio.run(asyncio.wait_for(run_game(mode, run_dir), GAME_LIVENESS))
    return results


@pytest.mark.timeout(MODULE_LIVENESS)
@pytest.mark.parametrize("mode", ["lockstep", "lockstep-again", "fast", "realtime", "plain-link"])
def test_c0_game_end_to_end(games: dict[str, tuple[dict[str, Any], Outcome]], mode: str) -> None:
    report, outcome = games[mode]
    check_game(report, outcome)


@pytest.mark.timeout(MODULE_LIVENESS)
@pytest.mark.parametrize("mode", ["lockstep-again", "fast", "realtime", "plain-link"])
def test_same_game_at_every_speed(
    games: dict[str, tuple[dict[str, Any], Outcome]], mode: str
) -> None:
    assert_same_game(games["lockstep"][0], games[mode][0])


@pytest.mark.timeout(MODULE_LIVENESS)
def test_lockstep_is_reproducible(games: dict[str, tuple[dict[str, Any], Outcome]]) -> None:
    """Two lockstep games are the same game to the last game time."""
    a, b = games["lockstep"][0], games["lockstep-again"][0]
    assert transitions(a) == transitions(b)
    assert a["point_events"] == b["point_events"]
    # The script ends 1 s after the last points; after that the referee box runs on until the
    # runner stops it (on the wall clock once the simulator is gone), so orders activated then
    # are no part of the scripted game.
    end = a["point_events"][-1]["game_time"] + 1.0
    assert [o for o in a["order_history"] if o["game_time"] <= end] == [
        o for o in b["order_history"] if o["game_time"] <= end
    ]


@pytest.mark.timeout(MODULE_LIVENESS)
@pytest.mark.parametrize("mode", ["fast", "realtime"])
def test_machine_state_times_at_every_speed(
    games: dict[str, tuple[dict[str, Any], Outcome]], mode: str
) -> None:
    assert_times_allowed(games["lockstep"][0], games[mode], SPEEDS[mode])
