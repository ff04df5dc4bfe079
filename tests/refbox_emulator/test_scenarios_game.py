"""Scenarios G01-G06 of rules-2016.md section 8.2 (game flow, fixture F16).
Each runs twice, direct and over the network (the ``games`` fixture, conftest.py)."""

from __future__ import annotations

import pytest

from field_model import Team
from refbox_emulator import GameState, MachineState, Phase
from refbox_emulator.lights import RED_BLINK
from refbox_emulator.products import BaseColor, CapColor
from tests.support.refbox_harness import TICK, Games
from wireformat.msgs.llsf_msgs import MachineCommands_pb2

pytestmark = pytest.mark.timeout(60)
CYAN, MAGENTA = Team.CYAN, Team.MAGENTA


def test_G01_full_game_flow_with_team_names(games: Games) -> None:
    g = games.new()
    assert (g.box.flow.state, g.phase) == (GameState.WAIT_START, Phase.PRE_GAME)
    g.start()
    assert g.phase is Phase.SETUP
    g.run_until(300 - TICK)
    assert g.phase is Phase.SETUP
    g.run_until(0, Phase.EXPLORATION)
    assert g.t == 0.0
    # The first tick (clock 0.04) only starts the clock: t = 300 is reached at clock 300.04.
    assert abs(g.now - (300 + TICK)) < TICK / 2
    g.run_until(240 - TICK)
    assert g.phase is Phase.EXPLORATION
    g.run_until(0, Phase.PRODUCTION)
    assert g.t == 0.0
    g.tick()
    assert g.t > 0


def test_G02_training_game_without_team_names_skips_setup(games: Games) -> None:
    g = games.new()
    g.start(names=False)
    assert g.phase is Phase.EXPLORATION
    assert g.box.flow.state is GameState.RUNNING


def test_G03_pause_freezes_game_time_and_machine_timers(games: Games) -> None:
    g = games.production()
    g.run_until(10)
    g.mps("M-CS2", MachineCommands_pb2.AVAILABLE)  # breaks it: input while not prepared
    broken_at = g.t
    g.prepare(CYAN, "C-BS", bs=(1, BaseColor.RED))
    g.mps("C-BS", MachineCommands_pb2.PROCESSED, MachineCommands_pb2.DELIVERED)
    g.mps("C-BS", MachineCommands_pb2.RETRIEVED)
    assert g.state("C-BS") is MachineState.WAIT_IDLE
    g.run_until(broken_at + 2)
    g.pause()
    paused_t = g.t
    g.run_for(20)
    assert g.t == paused_t
    assert g.state("M-CS2") is MachineState.BROKEN
    assert g.state("C-BS") is MachineState.WAIT_IDLE
    g.resume()
    g.run_until(broken_at + 5.05)
    assert g.state("C-BS") is MachineState.IDLE
    assert g.state("M-CS2") is MachineState.BROKEN
    g.run_until(broken_at + 29.9)
    assert g.state("M-CS2") is MachineState.BROKEN
    g.run_until(broken_at + 30.05)
    assert g.state("M-CS2") is MachineState.IDLE


def test_G04_different_score_ends_game_at_900(games: Games) -> None:
    g = games.production()
    g.run_until(8)
    g.ds(CYAN, 2)
    g.deliver(CYAN, BaseColor.BLACK, (), CapColor.GREY)
    g.run_until(900 - TICK)
    assert g.phase is Phase.PRODUCTION
    g.run_until(0, Phase.POST_GAME)
    assert g.box.flow.state is GameState.PAUSED
    assert not g.box.flow.overtime
    assert g.box.points == {CYAN: 30, MAGENTA: 0}
    assert all(m.lights == RED_BLINK for m in g.box.machines.values())
    assert not g.box.orders.orders[8].active


def test_G05_tie_goes_to_overtime_until_1200(games: Games) -> None:
    g = games.production()
    g.run_until(900)
    assert g.phase is Phase.PRODUCTION
    assert g.box.flow.overtime
    assert g.box.orders.orders[8].active
    assert "Entering over-time" in g.attentions()
    g.run_until(1200 - TICK)
    assert g.phase is Phase.PRODUCTION
    g.run_until(0, Phase.POST_GAME)
    assert g.box.flow.state is GameState.PAUSED
    assert 1200 <= g.t < 1200 + TICK + 1e-9


def test_G06_exploration_floored_separately_from_production(games: Games) -> None:
    g = games.exploration()
    g.report(MAGENTA, ("M-BS", "wrongtyp", 20))
    g.run_until(10, Phase.PRODUCTION)
    g.deliver(MAGENTA, BaseColor.BLACK, (), CapColor.GREY)  # DS never prepared: gate 0
    totals = g.box.scoreboard.phase_totals(MAGENTA)
    assert totals == {Phase.EXPLORATION: -6, Phase.PRODUCTION: 30}
    g.tick()
    assert g.box.points[MAGENTA] == 30
