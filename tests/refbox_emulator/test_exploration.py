"""Exploration records (rules-2016.md 4.3) and the ExplorationInfo zone lists (4.2)."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import Team, machine_team, zone_team
from refbox_emulator.exploration import ExplorationRecords, ReportEntry, exploration_zones
from refbox_emulator.placement import place_machines
from tests.support.refbox_harness import exploration_game

CYAN, MAGENTA = Team.CYAN, Team.MAGENTA


def test_unknown_name_creates_a_record_without_points() -> None:
    records = ExplorationRecords({"C-BS": 9}, {"BS": "BStype01"})
    outcome = records.report(CYAN, [ReportEntry("FOO", "x", 3), ReportEntry("C-BS", None, 9)])
    assert [a.points for a in outcome.awards] == [3]
    assert records.reported_by(CYAN) == ["FOO", "C-BS"]
    assert records.reported_by(MAGENTA) == []


def test_unknown_name_is_listed_in_machine_report_info() -> None:
    g = exploration_game()
    g.report(CYAN, ("FOO", "BStype01", 9))
    g.run_for(1.1)
    from refbox_emulator import Channel
    from wireformat.msgs.llsf_msgs import MachineReport_pb2

    info = g.sent(MachineReport_pb2.MachineReportInfo, Channel.CYAN)[-1]
    assert list(info.reported_machines) == ["FOO"]
    assert g.events() == []


def test_reports_count_from_any_channel_and_while_paused() -> None:
    from refbox_emulator import TcpClient

    g = exploration_game()
    g.pause()
    g.report(MAGENTA, ("M-BS", "BStype01", 21), origin=TcpClient(5))
    assert g.points(MAGENTA) == 8


@settings(deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_each_team_list_holds_its_six_machines_and_six_empty_zones(seed: int) -> None:
    zones = place_machines(random.Random(seed))
    for team in Team:
        listed = exploration_zones(zones, team)
        assert len(listed) == len(set(listed)) == 12
        own = {z for n, z in zones.items() if machine_team(n) is team}
        assert own <= set(listed)
        others = {z for n, z in zones.items() if machine_team(n) is not team}
        assert not others & set(listed)
        assert sum(zone_team(z) is not team for z in listed) == 2


def test_report_awards_and_completion_in_full() -> None:
    """rules-2016.md 4.3: the first type and the first zone each score once (+5/-4, +3/-2);
    a machine is complete when both are scored, and is announced complete only once."""
    records = ExplorationRecords({"C-BS": 9, "C-RS1": 3}, {"BS": "BStype01", "RS1": "RStype01"})
    first = records.report(CYAN, [ReportEntry("C-BS", "RStype01"), ReportEntry("C-RS1", None, 4)])
    assert [(a.team, a.points, a.reason) for a in first.awards] == [
        (CYAN, -4, "Wrong type reported for C-BS"),
        (CYAN, -2, "Wrong zone reported for C-RS1"),
    ]
    assert first.completed == {}
    second = records.report(
        CYAN, [ReportEntry("C-BS", "BStype01", 9), ReportEntry("C-RS1", "RStype01", 3)]
    )
    assert [(a.points, a.reason) for a in second.awards] == [
        (3, "Correct zone reported for C-BS"),
        (5, "Correct type reported for C-RS1"),
    ]
    assert second.completed == {"C-BS": False, "C-RS1": False}
    assert records.verdicts("C-BS") == (False, True) and records.verdicts("C-X") == (None, None)
    third = records.report(CYAN, [ReportEntry("C-BS", "BStype01", 9)])
    assert third.awards == [] and third.completed == {}
    ok = ExplorationRecords({"C-BS": 9}, {"BS": "BStype01"})
    done = ok.report(CYAN, [ReportEntry("C-BS", "BStype01", 9)])
    assert [(a.points, a.reason) for a in done.awards] == [
        (5, "Correct type reported for C-BS"),
        (3, "Correct zone reported for C-BS"),
    ]
    assert done.completed == {"C-BS": True}
