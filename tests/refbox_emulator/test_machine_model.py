"""Who drives the machines: the emulator's own model (no simulator), a simulator (instant
PROCESSED), or hand-sent events (rules-2016.md 5.7, ARCHITECTURE.md "Who owns machine time")."""

from __future__ import annotations

import pytest

from field_model import Side, Team
from refbox_emulator import MachineDriver, MachineModelError, MachineState, Phase, Workpiece
from refbox_emulator.machines import CsOperation
from refbox_emulator.products import BaseColor, CapColor, RingColor
from tests.support.refbox_harness import Game, f16_config
from wireformat.msgs.llsf_msgs import MachineCommands_pb2

CYAN = Team.CYAN
S = MachineState
RETRIEVE, MOUNT = int(CsOperation.RETRIEVE_CAP), int(CsOperation.MOUNT_CAP)
FAST = {"bs": (1.0, 2.0), "rs": (4.0, 6.0), "cs": (3.0, 5.0), "ds": (2.0, 4.0)}


def model_game(**overrides: object) -> Game:
    g = Game(f16_config(machine_driver=MachineDriver.INTERNAL, **overrides))
    g.start()
    g.set_phase(Phase.PRODUCTION)  # the referee skips ahead: setup and exploration don't matter
    g.run_until(1)
    return g


def wait_for(g: Game, machine: str, state: S, limit: float = 120) -> float:
    start = g.t
    while g.state(machine) is not state:
        assert g.t - start < limit, f"{machine} never reached {state}"
        g.tick()
    return g.t - start


def take(g: Game, machine: str) -> Workpiece:
    piece, _ = g.box.take_workpiece(machine)
    return piece


def test_c0_product_made_and_delivered_by_the_model_scores() -> None:
    g = model_game()
    g.prepare(CYAN, "C-BS", bs=(int(Side.INPUT), BaseColor.BLACK))
    took = wait_for(g, "C-BS", S.READY_AT_OUTPUT)
    assert 2.0 <= took <= 4.1  # rulebook default range of the base station
    base = take(g, "C-BS")
    assert g.state("C-BS") is S.WAIT_IDLE

    shelf = g.box.take_from_shelf("C-CS1")
    assert (shelf.base, shelf.cap) == (BaseColor.CLEAR, CapColor.GREY)
    g.prepare(CYAN, "C-CS1", cs=RETRIEVE)
    g.box.put_workpiece("C-CS1", shelf)
    assert g.state("C-CS1") is S.PROCESSING
    took = wait_for(g, "C-CS1", S.READY_AT_OUTPUT)
    assert 15.0 <= took <= 25.1
    assert take(g, "C-CS1").cap is None
    wait_for(g, "C-CS1", S.IDLE)
    assert g.box.machines["C-CS1"].holds_cap

    g.prepare(CYAN, "C-CS1", cs=MOUNT)
    g.box.put_workpiece("C-CS1", base)
    wait_for(g, "C-CS1", S.READY_AT_OUTPUT)
    product = take(g, "C-CS1")
    assert (product.base, product.rings, product.cap) == (BaseColor.BLACK, [], CapColor.GREY)

    g.prepare(CYAN, "C-DS", ds=2)
    g.box.put_workpiece("C-DS", product)
    mark = g.mark()
    took = wait_for(g, "C-DS", S.IDLE)
    assert 20.0 <= took <= 40.1
    assert sorted(g.points_since(mark)) == [10, 20]
    assert g.box.orders.orders[1].delivered[CYAN] == 1


def test_ring_station_mounts_the_prepared_colour_using_slide_bases() -> None:
    g = model_game(processing_times=FAST)
    g.box.feed_slide("C-RS1", Workpiece(BaseColor.RED, []))
    g.tick()
    g.box.feed_slide("C-RS1", Workpiece(BaseColor.RED, []))
    assert g.points(CYAN) == 4
    g.prepare(CYAN, "C-RS1", rs=RingColor.BLUE)
    g.box.put_workpiece("C-RS1", Workpiece(BaseColor.SILVER, []))
    wait_for(g, "C-RS1", S.READY_AT_OUTPUT)
    assert take(g, "C-RS1").rings == [RingColor.BLUE]
    assert g.box.machines["C-RS1"].loaded == 0


def test_model_time_is_production_time_and_stops_while_paused() -> None:
    g = model_game(
        processing_times={"bs": (10.0, 10.0), "rs": (40, 60), "cs": (15, 25), "ds": (20, 40)}
    )
    g.prepare(CYAN, "C-BS", bs=(int(Side.OUTPUT), BaseColor.RED))
    g.run_for(5)
    g.pause()
    g.run_for(30)
    assert g.state("C-BS") is S.PROCESSING
    g.resume()
    g.run_for(5.1)
    assert g.state("C-BS") is S.READY_AT_OUTPUT


def test_workpiece_on_an_unprepared_station_breaks_it_and_is_removed() -> None:
    g = model_game(processing_times=FAST)
    g.box.put_workpiece("C-CS2", Workpiece(BaseColor.RED, []))
    assert g.state("C-CS2") is S.BROKEN
    assert g.box.model is not None
    assert g.box.model.contents("C-CS2") == (None, None, None)
    with pytest.raises(MachineModelError):
        g.box.take_workpiece("C-CS2")


def test_delivering_a_piece_without_cap_is_invalid() -> None:
    g = model_game(processing_times=FAST)
    g.prepare(CYAN, "C-DS", ds=1)
    g.box.put_workpiece("C-DS", Workpiece(BaseColor.RED, []))
    wait_for(g, "C-DS", S.IDLE)
    assert "Invalid Order delivered" in g.attentions()
    assert g.events(CYAN) == []


def test_auto_driver_hands_over_to_a_simulator() -> None:
    g = Game(f16_config(machine_driver=MachineDriver.AUTO))
    g.start()
    g.run_until(1, Phase.PRODUCTION)
    assert g.box.driver is MachineDriver.AUTO
    g.box.put_workpiece("C-CS2", Workpiece(BaseColor.RED, []))  # the model works until then
    g.mps("C-RS1", MachineCommands_pb2.RESET)
    assert g.box.driver is MachineDriver.SIMULATOR
    with pytest.raises(MachineModelError):
        g.box.put_workpiece("C-CS1", Workpiece(BaseColor.RED, []))


def test_simulator_mode_processes_at_once_and_delivers_by_colour() -> None:
    g = Game(f16_config(machine_driver=MachineDriver.SIMULATOR))
    g.start()
    g.run_until(10, Phase.PRODUCTION)
    g.prepare(CYAN, "C-BS", bs=(int(Side.INPUT), BaseColor.BLACK))
    assert g.state("C-BS") is S.PROCESSED
    g.prepare(CYAN, "C-RS1", rs=RingColor.ORANGE)
    g.mps("C-RS1", MachineCommands_pb2.AVAILABLE)
    assert g.state("C-RS1") is S.PROCESSED
    g.mps("C-RS1", MachineCommands_pb2.DELIVERED)
    assert g.state("C-RS1") is S.READY_AT_OUTPUT
    g.prepare(CYAN, "C-DS", ds=2)
    g.mps("C-DS", MachineCommands_pb2.AVAILABLE)
    assert g.state("C-DS") is S.IDLE
    g.deliver(CYAN, BaseColor.BLACK, (), CapColor.GREY)
    assert g.points(CYAN) == 30
