"""The stricter (rulebook) modes behind the switches of StrictModes; defaults stay faithful."""

from __future__ import annotations

from field_model import RulesProfile, Team
from refbox_emulator import Channel, FromUdp, MachineState, Phase, StrictModes
from refbox_emulator.machines import CsOperation
from refbox_emulator.products import BaseColor
from tests.support.refbox_harness import Game, f16_config, f16_fixture

CYAN, MAGENTA = Team.CYAN, Team.MAGENTA


def strict_game(phase: Phase, rules: RulesProfile | None = None, **switches: bool) -> Game:
    g = Game(f16_config(strict=StrictModes(**switches)), rules)
    g.start()
    g.set_phase(phase)  # the referee skips ahead
    g.tick()
    return g


# The overtime rule does not depend on the length of production: a short one keeps tests fast.
SHORT = RulesProfile("short-production", production_duration=20.0, overtime_end=40.0)


def test_defaults_are_faithful() -> None:
    assert StrictModes() == StrictModes(
        distinct_point_events=False,
        prepare_busy_machine_breaks=False,
        exploration_reports_own_channel_only=False,
        no_overtime_on_zero_tie=False,
        down_resume_without_entry_actions=False,
    )


def test_prepare_busy_machine_breaks() -> None:
    g = strict_game(Phase.PRODUCTION, prepare_busy_machine_breaks=True)
    g.prepare(CYAN, "C-CS1", cs=int(CsOperation.RETRIEVE_CAP))
    g.prepare(CYAN, "C-CS1", cs=int(CsOperation.RETRIEVE_CAP))
    assert g.state("C-CS1") is MachineState.BROKEN


def test_exploration_reports_own_channel_only() -> None:
    g = strict_game(Phase.EXPLORATION, exploration_reports_own_channel_only=True)
    g.report(CYAN, ("C-BS", "BStype01", 9), origin=FromUdp(Channel.PUBLIC))
    g.report(CYAN, ("C-DS", "DStype01", 4), origin=FromUdp(Channel.MAGENTA))
    assert g.events() == []
    assert g.box.exploration.records == {}
    g.report(CYAN, ("C-BS", "BStype01", 9))
    assert g.points(CYAN) == 8


def test_no_overtime_on_zero_tie() -> None:
    g = strict_game(Phase.PRODUCTION, SHORT, no_overtime_on_zero_tie=True)
    g.run_until(0, Phase.POST_GAME)
    assert not g.box.flow.overtime
    assert 20 <= g.t < 20.1


def test_overtime_on_a_non_zero_tie_still_happens() -> None:
    g = strict_game(Phase.PRODUCTION, SHORT, no_overtime_on_zero_tie=True)
    g.run_until(10)
    g.deliver(CYAN, BaseColor.BLACK, (), 2)
    g.deliver(MAGENTA, BaseColor.BLACK, (), 2)
    g.run_until(20.1)
    assert g.phase is Phase.PRODUCTION and g.box.flow.overtime


def test_down_resume_without_entry_actions_keeps_the_broken_timer() -> None:
    early_down = f16_fixture().model_copy(update={"down_periods": {"CS1": (21.0, 91.0)}})
    games = []
    for strict in (False, True):
        g = Game(
            f16_config(fixture=early_down, strict={"down_resume_without_entry_actions": strict})
        )
        g.start()
        g.set_phase(Phase.PRODUCTION)
        g.run_until(1)
        g.mps("C-CS1", 2)  # AVAILABLE at IDLE: BROKEN at t = 1; DOWN [21, 91)
        g.run_until(91)
        games.append(g)
    faithful, strict_game_ = games
    assert faithful.state("C-CS1") is MachineState.BROKEN  # 30 s timer restarted at 91
    assert strict_game_.state("C-CS1") is MachineState.IDLE  # broken since 1: recovered at once
