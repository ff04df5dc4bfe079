"""The real 2016-1 refbox's rule cycle as the emulator models it: a re-firing message is handled
once per clock-moving SimTimeSync of its cycle (at least once), everything else once. The counts
are the ones measured against the real refbox (docs/match.md)."""

from __future__ import annotations

from refbox_emulator.cycles import CycleInbox, cycle_steps
from wireformat.msgs.llsf_msgs import (
    GameInfo_pb2,
    MachineCommands_pb2,
    OrderInfo_pb2,
    SimTimeSync_pb2,
)


def sync(t: float) -> SimTimeSync_pb2.SimTimeSync:
    msg = SimTimeSync_pb2.SimTimeSync(real_time_factor=0.0, paused=False)
    msg.sim_time.sec, msg.sim_time.nsec = int(t), round((t % 1) * 1e9)
    return msg


ADD = MachineCommands_pb2.MachineAddBase(machine_name="C-RS1")
NAME = GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=0)  # type: ignore[arg-type]


def times_handled(pending: list[object], last: float | None = 1.0) -> int:
    steps, _ = cycle_steps([(m, None) for m in pending], last)  # type: ignore[misc]
    return sum(m is ADD for m, _ in steps)


def test_re_fires_as_measured_against_the_real_refbox() -> None:
    assert times_handled([ADD]) == 1  # alone
    assert times_handled([sync(1.04), ADD]) == 1  # one sync before it
    assert times_handled([ADD, sync(1.04)]) == 1  # one sync after it
    assert times_handled([sync(1.04), sync(1.08), ADD]) == 2
    assert times_handled([ADD, sync(1.04), sync(1.08), sync(1.12)]) == 3


def test_a_sync_that_does_not_move_the_clock_re_fires_nothing() -> None:
    assert times_handled([sync(1.0), sync(1.0), ADD], last=1.0) == 1
    assert times_handled([sync(0.5), sync(0.7), ADD], last=1.0) == 2  # backwards moves it too
    assert times_handled([sync(2.0), sync(3.0), ADD], last=None) == 1  # the first sets the base


def test_other_messages_are_handled_once_after_the_first_sync() -> None:
    pending = [(sync(1.04), 0), (NAME, 1), (ADD, 2), (sync(1.08), 3)]
    steps, last = cycle_steps(pending, 1.0)  # type: ignore[arg-type]
    assert [o for _, o in steps] == [0, 1, 2, 3, 2]
    assert last == 1.08


def test_the_inbox_counts_re_fires_and_keeps_the_last_sync_across_cycles() -> None:
    inbox: CycleInbox[int] = CycleInbox()
    inbox.add(sync(1.0), 0)
    assert len(inbox.take()) == 1 and inbox.refired == 0
    for i, m in enumerate((ADD, sync(1.04), sync(1.08))):
        inbox.add(m, i)
    assert [o for _, o in inbox.take()] == [1, 0, 2, 0]
    assert inbox.refired == 1 and len(inbox) == 0


def test_of_two_machine_messages_in_a_cycle_the_later_is_handled_first() -> None:
    """CLIPS fires the newest activation first: a delivery report and the next workpiece's
    AVAILABLE of one cycle go AVAILABLE first (its gate then counts for the delivery)."""
    delivered = OrderInfo_pb2.SetOrderDeliveredByColor(team_color=0)
    available = MachineCommands_pb2.SetMachineState(machine_name="C-DS", state="AVAILABLE")
    pending = [(sync(1.04), 0), (delivered, 1), (available, 2)]
    steps, _ = cycle_steps(pending, 1.0)  # type: ignore[arg-type]
    assert [o for _, o in steps] == [0, 2, 1]
