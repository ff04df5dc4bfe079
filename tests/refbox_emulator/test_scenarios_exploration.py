"""Scenarios E01-E12 of rules-2016.md section 8.1 (phase EXPLORATION, fixture F16).
Each runs twice, direct and over the network (the ``games`` fixture, conftest.py)."""

from __future__ import annotations

import pytest

from field_model import Team
from refbox_emulator import Channel, Phase
from refbox_emulator.lights import (
    ALL_OFF,
    GREEN_BLINK,
    RED_BLINK,
    Lights,
    light_code_lights,
)
from tests.support.refbox_harness import GameBase, Games
from wireformat.msgs.llsf_msgs import ExplorationInfo_pb2, GameState_pb2, MachineReport_pb2

pytestmark = pytest.mark.timeout(60)
CYAN, MAGENTA = Team.CYAN, Team.MAGENTA
F16_CODES = {"BS": 2, "DS": 7, "RS1": 3, "RS2": 4, "CS1": 5, "CS2": 6}
F16_TYPES = {
    "BStype01": 2,
    "DStype01": 7,
    "R1type01": 3,
    "R2type01": 4,
    "C1type01": 5,
    "C2type01": 6,
}


def lights(game: GameBase, name: str) -> Lights:
    return game.box.machines[name].lights


def last_report_info(game: GameBase, team: Team) -> list[str]:
    infos = game.sent(MachineReport_pb2.MachineReportInfo, Channel.of(team))
    assert infos, "no MachineReportInfo sent"
    assert infos[-1].team_color == team
    return list(infos[-1].reported_machines)


def test_E01_correct_report_scores_type_and_zone(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("C-BS", "BStype01", 9))
    assert [p for p, _ in g.events(CYAN)] == [5, 3]
    assert g.points(CYAN, Phase.EXPLORATION) == 8
    assert lights(g, "C-BS") == GREEN_BLINK
    g.run_for(1.1)
    assert last_report_info(g, CYAN) == ["C-BS"]


def test_E02_wrong_zone_blinks_red(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("C-DS", "DStype01", 5))
    assert [p for p, _ in g.events(CYAN)] == [5, -2]
    assert lights(g, "C-DS") == RED_BLINK


def test_E03_fields_scored_once_each_in_any_message(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("C-RS1", None, 3))
    assert [p for p, _ in g.events(CYAN)] == [3]
    assert lights(g, "C-RS1") == light_code_lights(3)  # pattern until both fields are known
    g.run_for(1)
    g.report(CYAN, ("C-RS1", "xxxxxxxx", None))
    assert [p for p, _ in g.events(CYAN)] == [3, -4]
    assert lights(g, "C-RS1") == RED_BLINK
    g.run_for(1)
    g.report(CYAN, ("C-RS1", "R1type01", 3))
    assert [p for p, _ in g.events(CYAN)] == [3, -4]
    assert lights(g, "C-RS1") == RED_BLINK


def test_E04_machine_in_the_other_half(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("C-RS2", "R2type01", 22))
    assert sum(p for p, _ in g.events(CYAN)) == 8
    assert lights(g, "C-RS2") == GREEN_BLINK


def test_E05_mirror_zone_is_wrong(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("C-CS1", "C1type01", 12))
    assert [p for p, _ in g.events(CYAN)] == [5, -2]


def test_E06_negative_exploration_floored_in_game_state(games: Games) -> None:
    g = games.exploration()
    g.report(MAGENTA, ("M-BS", "wrongtyp", 20))
    assert [p for p, _ in g.events(MAGENTA)] == [-4, -2]
    assert g.box.scoreboard.phase_totals(MAGENTA)[Phase.EXPLORATION] == -6
    g.run_for(1.1)
    state = g.sent(GameState_pb2.GameState, Channel.PUBLIC)[-1]
    assert state.points_magenta == 0
    assert g.box.scoreboard.score(MAGENTA) == 0


def test_E07_other_teams_machine_creates_record_under_reporter(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("M-CS2", "C2type01", 14))
    assert g.events(CYAN) == []
    g.run_for(1)
    g.report(MAGENTA, ("M-CS2", "C2type01", 14))
    assert sum(p for p, _ in g.events(MAGENTA)) == 8
    assert g.events(CYAN) == []
    g.run_for(1.1)
    assert last_report_info(g, CYAN) == ["M-CS2"]
    assert "M-CS2" not in last_report_info(g, MAGENTA)


def test_E08_pause_switches_lights_off_and_resume_restores_them(games: Games) -> None:
    g = games.exploration()
    g.report(CYAN, ("C-BS", "BStype01", 9))
    g.report(CYAN, ("C-DS", "DStype01", 5))
    g.report(CYAN, ("C-RS1", None, 3))
    g.report(CYAN, ("C-RS1", "xxxxxxxx", None))
    g.run_until(30)
    g.pause()
    assert all(m.lights == ALL_OFF for m in g.box.machines.values())
    g.run_for(5)
    frozen = g.t
    mark = g.mark()
    g.report(CYAN, ("C-CS2", "C2type01", 2))
    assert g.points_since(mark, CYAN) == [5, 3]
    assert {e.game_time for e in g.box.scoreboard.events[mark:]} == {frozen}
    assert lights(g, "C-CS2") == GREEN_BLINK
    assert all(m.lights == ALL_OFF for n, m in g.box.machines.items() if n != "C-CS2")
    g.resume()
    g.tick()
    assert lights(g, "C-BS") == GREEN_BLINK
    assert lights(g, "C-CS2") == GREEN_BLINK
    assert lights(g, "C-RS1") == RED_BLINK
    assert lights(g, "C-DS") == RED_BLINK
    for name in ("C-RS2", "C-CS1", "M-BS", "M-DS", "M-RS1", "M-RS2", "M-CS1", "M-CS2"):
        assert lights(g, name) == light_code_lights(F16_CODES[name[2:]]), name


def test_E09_first_entry_of_a_machine_in_a_message_wins(games: Games) -> None:
    g = games.exploration()
    g.report(MAGENTA, ("M-RS1", "R1type01", 15), ("M-RS1", "bad", 1))
    assert [p for p, _ in g.events(MAGENTA)] == [5, 3]


def test_E10_exploration_info_content(games: Games) -> None:
    g = games.exploration()
    g.run_for(2.1)
    infos = g.sent(ExplorationInfo_pb2.ExplorationInfo, Channel.PUBLIC)
    assert len(infos) >= 2
    info = infos[-1]
    signals = {s.type: {(light.color, light.state) for light in s.lights} for s in info.signals}
    assert set(signals) == set(F16_TYPES)
    for type_string, code in F16_TYPES.items():
        assert signals[type_string] == set(light_code_lights(code).items())
        assert all(state in (0, 1) for _, state in signals[type_string])  # steady lights only
    zones = [(z.zone, z.team_color) for z in info.zones]
    cyan = [*range(1, 10), 22, 11, 24]
    magenta = [*range(13, 22), 10, 23, 12]
    assert zones == [(z, 0) for z in cyan] + [(z, 1) for z in magenta]


def test_E10_signal_order_is_shuffled_per_message(games: Games) -> None:
    g = games.exploration()
    g.run_for(20.1)
    orders = {tuple(s.type for s in i.signals) for i in g.sent(ExplorationInfo_pb2.ExplorationInfo)}
    assert len(orders) > 5


def test_E11_exploration_lasts_240_s_even_when_all_reported(games: Games) -> None:
    g = games.exploration()
    g.run_until(60)
    zones = g.box.params.zones
    types = g.box.params.type_strings
    for team in Team:
        entries = [(n, types[n[2:]], z) for n, z in zones.items() if n[0] == team.prefix]
        g.report(team, *entries)
    assert g.points(CYAN) == g.points(MAGENTA) == 48
    g.run_until(239.9)
    assert g.phase is Phase.EXPLORATION
    g.run_until(0, Phase.PRODUCTION)
    assert g.box.flow.game_time == 0.0


def test_E12_reports_after_exploration_are_ignored(games: Games) -> None:
    g = games.exploration()
    g.run_until(0, Phase.PRODUCTION)
    g.report(MAGENTA, ("M-DS", "DStype01", 16))
    assert g.events(MAGENTA) == []
    assert "M-DS" not in g.box.exploration.records
