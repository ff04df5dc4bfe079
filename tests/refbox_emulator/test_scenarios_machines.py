"""Scenarios M01-M12 of rules-2016.md section 8.3 (machines in PRODUCTION, fixture F16).
Each runs twice, direct and over the network (the ``games`` fixture, conftest.py)."""

from __future__ import annotations

import pytest

from field_model import Team
from refbox_emulator import Channel, MachineState, Phase
from refbox_emulator.lights import (
    BROKEN_LIGHTS,
    GREEN_ON,
    GREEN_YELLOW_ON,
    RED_ON,
    YELLOW_BLINK,
    YELLOW_ON,
)
from refbox_emulator.machines import CsOperation
from refbox_emulator.products import BaseColor, RingColor
from tests.support.refbox_harness import TICK, Games
from wireformat.msgs.llsf_msgs import AttentionMessage_pb2, MachineCommands_pb2

pytestmark = pytest.mark.timeout(60)
CYAN, MAGENTA = Team.CYAN, Team.MAGENTA
AVAILABLE, PROCESSED = MachineCommands_pb2.AVAILABLE, MachineCommands_pb2.PROCESSED
DELIVERED, RETRIEVED = MachineCommands_pb2.DELIVERED, MachineCommands_pb2.RETRIEVED
RETRIEVE, MOUNT = int(CsOperation.RETRIEVE_CAP), int(CsOperation.MOUNT_CAP)
S = MachineState


def test_M01_base_station_cycle(games: Games) -> None:
    g = games.production()
    g.run_until(5)
    g.prepare(CYAN, "C-BS", bs=(1, BaseColor.RED))
    m = g.box.machines["C-BS"]
    assert (m.state, m.lights) == (S.PROCESSING, GREEN_YELLOW_ON)
    g.mps("C-BS", PROCESSED)
    assert (m.state, m.lights) == (S.PROCESSED, GREEN_YELLOW_ON)
    g.mps("C-BS", DELIVERED)
    assert (m.state, m.lights) == (S.READY_AT_OUTPUT, YELLOW_ON)
    g.mps("C-BS", RETRIEVED)
    retrieved_at = g.t
    assert (m.state, m.lights) == (S.WAIT_IDLE, YELLOW_BLINK)
    g.run_until(retrieved_at + 5 - TICK / 2)
    assert m.state is S.WAIT_IDLE
    g.run_until(retrieved_at + 5 + TICK / 2)
    assert (m.state, m.lights) == (S.IDLE, GREEN_ON)


def test_M02_ring_colour_of_the_other_station_breaks(games: Games) -> None:
    g = games.production()
    g.prepare(CYAN, "C-RS1", rs=RingColor.GREEN)
    m = g.box.machines["C-RS1"]
    assert (m.state, m.lights) == (S.BROKEN, BROKEN_LIGHTS)
    attention = g.sent(AttentionMessage_pb2.AttentionMessage)[-1]
    assert "invalid ring color" in attention.message
    assert attention.team_color == CYAN


def test_M03_mount_cap_without_cap_breaks(games: Games) -> None:
    g = games.production()
    g.prepare(CYAN, "C-CS2", cs=MOUNT)
    assert g.state("C-CS2") is S.BROKEN


def test_M04_retrieve_cap_cycle_then_retrieve_again_breaks(games: Games) -> None:
    g = games.production()
    g.prepare(CYAN, "C-CS1", cs=RETRIEVE)
    assert g.state("C-CS1") is S.PREPARED
    g.prepare(CYAN, "C-CS1", cs=RETRIEVE)
    assert g.state("C-CS1") is S.PREPARED
    g.mps("C-CS1", AVAILABLE)
    assert g.state("C-CS1") is S.PROCESSING
    g.mps("C-CS1", PROCESSED)
    assert g.state("C-CS1") is S.PROCESSED
    g.mps("C-CS1", DELIVERED)
    assert g.state("C-CS1") is S.READY_AT_OUTPUT
    g.mps("C-CS1", RETRIEVED)
    g.run_for(5.1)
    m = g.box.machines["C-CS1"]
    assert m.state is S.IDLE
    assert m.holds_cap
    g.prepare(CYAN, "C-CS1", cs=RETRIEVE)
    assert g.state("C-CS1") is S.BROKEN


def test_M05_delivery_station_without_instruction_breaks(games: Games) -> None:
    g = games.production()
    g.prepare(CYAN, "C-DS")
    assert g.state("C-DS") is S.BROKEN


def test_M06_prepare_of_other_team_or_on_other_channel_changes_nothing(games: Games) -> None:
    g = games.production()
    g.prepare(CYAN, "M-DS", ds=1)
    assert g.state("M-DS") is S.IDLE
    g.prepare(CYAN, "C-DS", ds=1, channel=Channel.MAGENTA)
    assert g.state("C-DS") is S.IDLE
    denied = g.sent(AttentionMessage_pb2.AttentionMessage)[-1]
    assert denied.team_color == MAGENTA  # told to the channel's team
    assert all(m.state is S.IDLE for m in g.box.machines.values())


def test_M07_input_while_not_prepared_breaks(games: Games) -> None:
    g = games.production()
    g.mps("M-CS2", AVAILABLE)
    m = g.box.machines["M-CS2"]
    assert m.state is S.BROKEN
    assert "input while not prepared" in m.broken_reason


def test_M08_slide_base_points_stay_after_insufficient_bases(games: Games) -> None:
    g = games.production()
    g.run_until(1)
    g.add_base("C-RS1")
    assert g.events(CYAN) == [(2, "Added additional base to C-RS1")]
    g.prepare(CYAN, "C-RS1", rs=RingColor.BLUE)
    assert g.state("C-RS1") is S.PREPARED
    g.mps("C-RS1", AVAILABLE)
    m = g.box.machines["C-RS1"]
    assert m.state is S.BROKEN
    assert "insufficient bases (1 < 2)" in m.broken_reason
    g.run_until(g.t + 30.1)
    assert m.state is S.IDLE
    assert m.loaded == 0
    assert g.points(CYAN) == 2


def test_M09_fourth_base_breaks_without_points(games: Games) -> None:
    g = games.production()
    g.run_until(1)
    g.add_base("M-RS2", 3)
    assert g.points_since(0, MAGENTA) == [2, 2, 2]
    g.add_base("M-RS2")
    assert g.points_since(0, MAGENTA) == [2, 2, 2]
    assert g.state("M-RS2") is S.BROKEN


def test_M10_ring_mount_uses_loaded_bases(games: Games) -> None:
    g = games.production()
    g.run_until(1)
    g.add_base("M-RS1", 2)
    g.prepare(MAGENTA, "M-RS1", rs=RingColor.BLUE)
    g.mps("M-RS1", AVAILABLE)
    m = g.box.machines["M-RS1"]
    assert m.state is S.PROCESSING
    assert m.loaded == 2
    g.mps("M-RS1", PROCESSED)
    assert m.state is S.PROCESSED
    assert m.loaded == 0
    assert g.points(MAGENTA) == 4


def test_M11_prepare_while_paused_is_dropped(games: Games) -> None:
    g = games.production()
    g.run_until(3)
    g.pause()
    g.prepare(MAGENTA, "M-DS", ds=1)
    g.run_for(1)
    g.resume()
    g.run_for(1)
    assert g.state("M-DS") is S.IDLE


def test_M12_scheduled_down_time_defers_events(games: Games) -> None:
    g = games.production()
    g.run_until(615)
    g.prepare(CYAN, "C-CS1", cs=RETRIEVE)
    assert g.state("C-CS1") is S.PREPARED
    g.run_until(621 - TICK / 2)
    assert g.state("C-CS1") is S.PREPARED
    g.run_until(621)
    for name in ("C-CS1", "M-CS1"):
        assert (g.state(name), g.box.machines[name].lights) == (S.DOWN, RED_ON)
    g.prepare(MAGENTA, "M-CS1", cs=RETRIEVE)
    assert g.state("M-CS1") is S.DOWN
    g.run_until(630)
    g.mps("C-CS1", AVAILABLE)
    g.mps("M-CS1", AVAILABLE)
    assert g.state("C-CS1") is S.DOWN
    assert g.state("M-CS1") is S.DOWN
    g.run_until(691 - TICK / 2)
    assert g.state("C-CS1") is S.DOWN
    g.run_until(691)
    assert g.state("C-CS1") is S.PROCESSING
    assert g.state("M-CS1") is S.BROKEN
    assert g.phase is Phase.PRODUCTION
