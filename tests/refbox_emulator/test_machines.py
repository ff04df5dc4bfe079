"""The MPS state machine (rules-2016.md 5.4-5.6) without an engine."""

from __future__ import annotations

from field_model import MachineType, Side, Team
from refbox_emulator.lights import GREEN_BLINK, GREEN_ON, GREEN_YELLOW_ON, RED_ON
from refbox_emulator.machines import (
    BsInstruction,
    CsInstruction,
    CsOperation,
    DeliverProduct,
    Dispense,
    DsInstruction,
    Machine,
    MachineEffects,
    MachineState,
    MpsEvent,
    RsInstruction,
)
from refbox_emulator.parameters import DownPeriod
from refbox_emulator.products import BaseColor, RingColor

S = MachineState
COSTS = {RingColor.BLUE: 2, RingColor.GREEN: 1, RingColor.ORANGE: 0, RingColor.YELLOW: 0}


def rs(down: DownPeriod | None = None) -> Machine:
    return Machine(
        "C-RS1", Team.CYAN, MachineType.RS, 3, (RingColor.BLUE, RingColor.ORANGE), COSTS, down
    )


def test_prepared_blinks_green_for_3_s() -> None:
    m, fx = rs(), MachineEffects()
    m.prepare(RsInstruction(RingColor.ORANGE), 10.0, fx)
    assert m.lights == GREEN_BLINK
    m.tick(12.9, fx)
    assert m.lights == GREEN_BLINK
    m.tick(13.0, fx)
    assert (m.state, m.lights) == (S.PREPARED, GREEN_ON)


def test_prepare_of_a_busy_machine_is_ignored() -> None:
    m, fx = rs(), MachineEffects()
    assert m.prepare(RsInstruction(RingColor.ORANGE), 1.0, fx)
    assert not m.prepare(RsInstruction(RingColor.BLUE), 2.0, fx)
    assert m.instruction == RsInstruction(RingColor.ORANGE)


def test_available_after_processing_breaks_and_reset_returns_to_idle() -> None:
    m, fx = rs(), MachineEffects()
    m.prepare(RsInstruction(RingColor.ORANGE), 1.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 2.5, fx)  # while PROCESSING: nothing
    assert m.state is S.PROCESSING
    m.mps_event(MpsEvent.PROCESSED, 3.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 4.0, fx)
    assert m.state is S.BROKEN
    m.add_base(5.0, fx)
    m.mps_event(MpsEvent.RESET, 6.0, fx)
    assert (m.state, m.loaded, m.instruction) == (S.IDLE, 1, None)  # bases kept by a reset


def test_broken_recovery_voids_bases_and_drops_the_cap() -> None:
    cs, fx = Machine("C-CS1", Team.CYAN, MachineType.CS, 24), MachineEffects()
    cs.holds_cap = True
    cs.prepare(CsInstruction(CsOperation.RETRIEVE_CAP), 1.0, fx)
    assert cs.state is S.BROKEN
    cs.tick(31.0, fx)
    assert cs.state is S.BROKEN  # not more than 30 s yet
    cs.tick(31.04, fx)
    assert (cs.state, cs.holds_cap) == (S.IDLE, False)


def test_bs_dispenses_with_colour_and_side() -> None:
    bs, fx = Machine("M-BS", Team.MAGENTA, MachineType.BS, 21), MachineEffects()
    bs.prepare(BsInstruction(Side.OUTPUT, BaseColor.SILVER), 1.0, fx)
    assert bs.state is S.PROCESSING
    assert Dispense("M-BS", BaseColor.SILVER, Side.OUTPUT) in fx.commands


def test_ds_remembers_gate_and_goes_idle_on_processed() -> None:
    ds, fx = Machine("C-DS", Team.CYAN, MachineType.DS, 4), MachineEffects()
    ds.prepare(DsInstruction(0), 1.0, fx)  # gate 0 is accepted
    assert ds.state is S.PREPARED
    ds.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    ds.mps_event(MpsEvent.PROCESSED, 3.0, fx)
    assert (ds.state, ds.ds_last_gate) == (S.IDLE, 0)


def test_instant_processing_in_simulation_mode() -> None:
    m, fx = rs(), MachineEffects()
    m.instant_processing = True
    m.prepare(RsInstruction(RingColor.ORANGE), 1.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    assert m.state is S.PROCESSED


def test_down_is_half_open_and_restores_the_state() -> None:
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.tick(99.96, fx)
    assert m.state is S.IDLE
    m.tick(100.0, fx)
    assert (m.state, m.lights) == (S.DOWN, RED_ON)
    m.add_base(110.0, fx)  # the slide counts while DOWN
    assert m.loaded == 1
    m.tick(129.99, fx)
    assert m.state is S.DOWN
    m.tick(130.0, fx)  # t == end: up again (the refbox livelocks here)
    assert (m.state, m.lights) == (S.IDLE, GREEN_ON)


def test_leaving_down_rerun_subtracts_ring_cost_twice() -> None:
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.add_base(1.0, fx)
    m.add_base(2.0, fx)
    m.add_base(3.0, fx)
    m.prepare(RsInstruction(RingColor.BLUE), 50.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 51.0, fx)
    m.mps_event(MpsEvent.PROCESSED, 52.0, fx)
    assert m.loaded == 1
    m.tick(100.0, fx)
    m.tick(130.0, fx)
    assert (m.state, m.loaded) == (S.PROCESSED, -1)  # quirk 4


def test_leaving_down_without_rerun_keeps_counters_and_timer() -> None:
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.rerun_entry_after_down = False
    m.prepare(RsInstruction(RingColor.GREEN), 90.0, fx)  # breaks: not this station's colour
    m.tick(100.0, fx)
    m.tick(129.96, fx)
    assert m.state is S.DOWN
    m.tick(130.0, fx)
    assert m.state is S.IDLE  # back to BROKEN, whose 30 s since t = 90 are over


def test_leaving_down_restarts_the_broken_timer() -> None:
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.prepare(RsInstruction(RingColor.GREEN), 90.0, fx)
    m.tick(100.0, fx)
    m.tick(130.0, fx)
    m.tick(150.0, fx)
    assert m.state is S.BROKEN
    m.tick(160.04, fx)
    assert m.state is S.IDLE


def test_deferred_events_apply_in_order_after_down() -> None:
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.prepare(RsInstruction(RingColor.ORANGE), 90.0, fx)
    m.tick(100.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 110.0, fx)
    m.mps_event(MpsEvent.PROCESSED, 111.0, fx)
    assert m.state is S.DOWN
    m.tick(130.0, fx)
    assert m.state is S.PROCESSED
    assert [c.new for c in fx.changes][-3:] == [S.PREPARED, S.PROCESSING, S.PROCESSED]


def test_delivery_gate_is_last_processed_then_prepared_then_wildcard() -> None:
    ds, fx = Machine("C-DS", Team.CYAN, MachineType.DS, 4), MachineEffects()
    ds.prepare(DsInstruction(3), 1.0, fx)
    ds.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    ds.mps_event(MpsEvent.PROCESSED, 3.0, fx)
    ds.prepare(DsInstruction(1), 4.0, fx)
    assert ds.consume_gate() == 3
    assert ds.consume_gate() == 1  # the prepared one
    assert ds.consume_gate() == 0


def _broken_by(cause: str) -> tuple[Machine, MachineEffects]:
    m, fx = rs(), MachineEffects()
    if cause == "rule":
        m.break_down("C-RS1: prepared with a foreign ring", 40.0, fx)
    else:
        for t in (10.0, 20.0, 30.0):
            m.add_base(t, fx)
        m.add_base(40.0, fx)  # a fourth base with three loaded: too many
    return m, fx


def test_a_broken_machine_records_why_and_when_and_recovers_30_s_later() -> None:
    """rules-2016.md 5.4: BROKEN for 30 s, then IDLE; the reason goes to the team as attention."""
    for cause, reason in (("rule", "C-RS1: prepared with a foreign ring"), ("slide", "too many")):
        m, fx = _broken_by(cause)
        change = fx.changes[-1]
        assert (change.game_time, change.old, change.new) == (40.0, S.IDLE, S.BROKEN), cause
        assert reason in change.reason and reason in m.broken_reason
        assert fx.attentions[-1][0] is Team.CYAN and reason in fx.attentions[-1][1]
        m.tick(70.0, fx)
        assert m.state is S.BROKEN, cause  # exactly 30 s: not yet
        m.tick(70.1, fx)
        assert m.state is S.IDLE, cause


def test_a_new_machine_is_idle_empty_and_green() -> None:
    m = rs()
    assert (m.state, m.since, m.lights, m.instruction) == (S.IDLE, 0.0, GREEN_ON, None)
    assert (m.holds_cap, m.loaded, m.deferred, m.broken_reason) == (False, 0, [], "")
    assert m.ds_last_gate is None and m.state_before_down is None


def _down_and_back(rerun: bool, prepared: bool) -> tuple[Machine, MachineEffects]:
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.rerun_entry_after_down = rerun
    m.prepare(RsInstruction(RingColor.ORANGE), 90.0, fx)
    if not prepared:
        m.mps_event(MpsEvent.AVAILABLE, 95.0, fx)  # PROCESSING when the down time starts
    m.tick(100.0, fx)
    m.tick(130.0, fx)
    return m, fx


def test_leaving_down_restores_state_lights_and_reports_why() -> None:
    """rules-2016.md 5.4: after DOWN the machine is back in its state; a PREPARED machine shows
    steady green (its 3 s of blinking are over); the change is reported 'down time over'."""
    for rerun in (True, False):
        m, fx = _down_and_back(rerun, prepared=True)
        change = fx.changes[-1]
        assert (change.machine, change.game_time, change.old, change.new) == (
            "C-RS1", 130.0, S.DOWN, S.PREPARED
        ), rerun  # fmt: skip
        assert change.reason == "down time over"
        assert m.state is S.PREPARED and m.state_before_down is None
    m, _ = _down_and_back(rerun=False, prepared=True)
    assert m.lights == GREEN_ON
    m, fx = _down_and_back(rerun=False, prepared=False)
    assert (m.state, m.lights) == (S.PROCESSING, GREEN_YELLOW_ON)
    assert fx.changes[-1].reason == "down time over"


def _history(fx: MachineEffects) -> list[tuple[float, S, S, str]]:
    return [(c.game_time, c.old, c.new, c.reason) for c in fx.changes]


def test_the_game_report_history_has_every_change_with_its_time_and_why() -> None:
    """The report's machine history (engine -> report.machine_changes): each transition of a
    ring station's whole cycle, a break and its recovery, a reset and a down period, with the
    production time it happened at and the reason the referee box gives."""
    m, fx = rs(DownPeriod(100.0, 130.0)), MachineEffects()
    m.prepare(RsInstruction(RingColor.ORANGE), 1.0, fx)
    m.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    m.mps_event(MpsEvent.PROCESSED, 3.0, fx)
    m.mps_event(MpsEvent.DELIVERED, 4.0, fx)
    m.mps_event(MpsEvent.RETRIEVED, 5.0, fx)
    for t in (6.0, 8.0, 11.0):
        m.tick(t, fx)
    m.mps_event(MpsEvent.AVAILABLE, 20.0, fx)  # not prepared
    m.tick(40.0, fx)
    m.tick(55.0, fx)
    m.prepare(RsInstruction(RingColor.BLUE), 60.0, fx)
    m.mps_event(MpsEvent.RESET, 61.0, fx)
    m.tick(100.0, fx)
    m.mps_event(MpsEvent.RESET, 110.0, fx)  # while DOWN: applied when it is over
    m.tick(130.0, fx)
    assert _history(fx) == [
        (1.0, S.IDLE, S.PREPARED, "prepared"),
        (2.0, S.PREPARED, S.PROCESSING, "workpiece at input"),
        (3.0, S.PROCESSING, S.PROCESSED, "processing finished"),
        (4.0, S.PROCESSED, S.READY_AT_OUTPUT, "workpiece at output"),
        (5.0, S.READY_AT_OUTPUT, S.WAIT_IDLE, "workpiece retrieved"),
        (11.0, S.WAIT_IDLE, S.IDLE, "output cleared"),
        (20.0, S.IDLE, S.BROKEN, "C-RS1: input while not prepared"),
        (55.0, S.BROKEN, S.IDLE, "recovered"),
        (60.0, S.IDLE, S.PREPARED, "prepared"),
        (61.0, S.PREPARED, S.IDLE, "reset"),
        (100.0, S.IDLE, S.DOWN, "scheduled down time"),
        (130.0, S.DOWN, S.IDLE, "down time over"),
        (130.0, S.IDLE, S.IDLE, "reset"),
    ]


def test_bs_and_ds_histories_and_the_gate_the_ds_is_told() -> None:
    bs, fx = Machine("C-BS", Team.CYAN, MachineType.BS, 1), MachineEffects()
    bs.prepare(BsInstruction(Side.INPUT, BaseColor.RED), 1.0, fx)
    assert _history(fx) == [
        (1.0, S.IDLE, S.PREPARED, "prepared"),
        (1.0, S.PREPARED, S.PROCESSING, "dispense"),
    ]
    ds, fx = Machine("C-DS", Team.CYAN, MachineType.DS, 1), MachineEffects()
    ds.prepare(DsInstruction(2), 1.0, fx)
    ds.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    assert ds.instruction is None  # the prepared gate became the last gate
    assert fx.commands == [DeliverProduct("C-DS", 2)]
    ds.mps_event(MpsEvent.PROCESSED, 3.0, fx)
    assert _history(fx)[-1] == (3.0, S.PROCESSING, S.IDLE, "product delivered")
    rs1, fx = rs(), MachineEffects()
    rs1.instant_processing = True  # simulation mode: done when the workpiece arrives
    rs1.prepare(RsInstruction(RingColor.ORANGE), 1.0, fx)
    rs1.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    assert _history(fx)[-1] == (2.0, S.PROCESSING, S.PROCESSED, "processing finished")


def test_a_bad_prepare_breaks_the_machine_naming_it_and_counts_as_taken() -> None:
    m, fx = rs(), MachineEffects()
    assert m.prepare(RsInstruction(RingColor.GREEN), 5.0, fx) is True  # not ignored: broken
    assert _history(fx) == [(5.0, S.IDLE, S.BROKEN, "Prepare for C-RS1: invalid ring color GREEN")]
    assert m.broken_reason == "Prepare for C-RS1: invalid ring color GREEN"


def test_a_reset_forgets_instruction_gate_and_cap() -> None:
    cs, fx = Machine("C-CS1", Team.CYAN, MachineType.CS, 24), MachineEffects()
    cs.prepare(CsInstruction(CsOperation.RETRIEVE_CAP), 1.0, fx)
    cs.mps_event(MpsEvent.AVAILABLE, 2.0, fx)
    cs.mps_event(MpsEvent.PROCESSED, 3.0, fx)
    assert cs.holds_cap is True
    cs.prepare(CsInstruction(CsOperation.MOUNT_CAP), 4.0, fx)
    cs.ds_last_gate = 3
    cs.mps_event(MpsEvent.RESET, 5.0, fx)
    assert cs.instruction is None and cs.ds_last_gate is None and cs.holds_cap is False
    # only a retrieved workpiece at the output ends READY-AT-OUTPUT
    m, fx = rs(), MachineEffects()
    m.mps_event(MpsEvent.RETRIEVED, 1.0, fx)
    assert m.state is S.IDLE and fx.changes == []


def test_a_machine_prepared_just_before_its_down_time_is_steady_green_after_it() -> None:
    """rules-2016.md 5.4: back from DOWN a PREPARED machine shows steady green, also when it
    went DOWN within its 3 s of blinking."""
    m, fx = rs(DownPeriod(100.0, 101.0)), MachineEffects()
    m.rerun_entry_after_down = False
    m.prepare(RsInstruction(RingColor.ORANGE), 99.0, fx)
    m.tick(100.0, fx)
    m.tick(101.0, fx)
    assert (m.state, m.lights) == (S.PREPARED, GREEN_ON)


def test_tcp_machine_info_counts_slide_bases_and_a_retrieved_cap_like_the_2016_refbox() -> None:
    """net.clp's net-create-Machine for TCP clients: ``loaded_with`` is bases-added minus
    bases-used on an RS, 1 or 0 for a CS by cs-retrieved, and not set for the others."""
    from refbox_emulator.messages import machine_info_full

    ring, fx = rs(), MachineEffects()
    ring.add_base(1.0, fx)
    ring.add_base(2.0, fx)
    cs = Machine("C-CS1", Team.CYAN, MachineType.CS, 24)
    cs.holds_cap = True
    bs = Machine("C-BS", Team.CYAN, MachineType.BS, 9)
    msg = machine_info_full([ring, cs, bs], True, None, {}, 0.0)
    by_name = {m.name: m for m in msg.machines}
    assert by_name[ring.name].loaded_with == 2
    assert by_name["C-CS1"].HasField("loaded_with") and by_name["C-CS1"].loaded_with == 1
    assert not by_name["C-BS"].HasField("loaded_with")
