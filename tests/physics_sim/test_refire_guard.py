"""The re-fire guard: every machine event shares a real refbox's rule cycle with at most one
clock-moving SimTimeSync, wherever the cycle boundaries fall and however late a cycle runs, up to
twice the guard's gap; the gap widens with the refbox's silences."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics_sim.refbox_messages import sim_time_sync
from physics_sim.refire_guard import ADAPT, MAX_GAP, RefireGuard
from refbox_emulator.cycles import CYCLE_PERIOD
from wireformat.msgs.llsf_msgs import MachineCommands_pb2, OrderInfo_pb2, SimTimeSync_pb2


def add_base(name: str = "C-RS1") -> MachineCommands_pb2.MachineAddBase:
    return MachineCommands_pb2.MachineAddBase(machine_name=name)


def sync(t: float) -> SimTimeSync_pb2.SimTimeSync:
    return sim_time_sync(round(t * 1e9), 0.0, False)  # type: ignore[return-value]


def test_syncs_go_at_least_a_gap_apart_and_only_the_newest_of_a_gap_goes() -> None:
    g = RefireGuard(gap=0.2)
    g.push([sync(1.0)], now=10.0)
    assert g.release(10.0) == [sync(1.0)]
    for i, now in enumerate((10.04, 10.08, 10.12, 10.16)):
        g.push([sync(1.1 + i / 10)], now=now)
        assert g.release(now) == []
    assert g.release_at == 10.2
    assert g.release(10.2) == [sync(1.4)]
    assert g.stats.syncs_left_out == 3 and g.stats.syncs_sent == 2


def test_an_event_goes_alone_a_gap_after_the_last_sync_and_the_next_sync_a_gap_after_it() -> None:
    g = RefireGuard(gap=0.2)
    g.push([sync(1.0)], now=10.0)
    assert g.release(10.0) == [sync(1.0)]
    g.push([sync(1.1), add_base()], now=10.05)  # the event's step and its sync
    assert g.release(10.05) == []  # only 50 ms after the last sync
    assert g.release_at == 10.2
    assert g.release(10.2) == [add_base()]  # alone: its step's sync waits
    assert g.release_at == pytest.approx(10.4)
    assert g.release(10.39) == []
    assert g.release(10.4) == [sync(1.1)]
    assert g.stats.events == 1
    assert abs(g.stats.held - 0.15) < 1e-9


def test_events_of_one_station_go_a_gap_apart_others_together() -> None:
    """In one cycle the refbox's rules do not keep the messages' order (a delivery after the
    next workpiece's AVAILABLE took that order's gate): one event per station at a time."""
    g = RefireGuard(gap=0.2)
    delivered = OrderInfo_pb2.SetOrderDeliveredByColor(team_color=0)
    available = MachineCommands_pb2.SetMachineState(machine_name="C-DS", state="AVAILABLE")
    g.push([add_base("C-RS1"), delivered, add_base("C-RS2"), available], now=0.0)
    assert g.release(0.0) == [add_base("C-RS1"), delivered, add_base("C-RS2")]
    g.push([sync(1.0)], now=0.1)
    assert g.release(0.1) == []
    assert g.release(0.2) == [available]  # the same station: another cycle
    assert g.release(0.3) == [] and g.release(0.4) == [sync(1.0)]


def test_a_silent_refbox_widens_the_gap_for_a_while() -> None:
    g = RefireGuard(gap=0.2)
    for i in range(10):  # RobotInfo and MachineInfo every 0.125 s: no stall
        g.heard(i * 0.125)
    assert g.current_gap == 0.2
    g.heard(1.125 + 0.8)  # silent for 0.8 s: the refbox stalled
    assert g.current_gap == pytest.approx(ADAPT * 0.8)
    g.heard(1.925 + 4.0)  # a 4 s silence (say the refbox was stopped): capped
    assert g.current_gap == MAX_GAP
    for i in range(1, 400):  # 50 s of normal chatter: the window forgets the stalls
        g.heard(5.925 + i * 0.125)
    assert g.current_gap == 0.2
    assert g.stats.longest_silence == 4.0
    g.flush()  # the link closed: the silence until the next link is no stall
    g.heard(1000.0)
    assert g.current_gap == 0.2


def _runs_hold_at_most_one_sync_per_event(
    sent: list[tuple[float, object]], runs: list[float]
) -> None:
    """Group what was sent into the refbox's rule runs (each handles everything that arrived
    since the run before) and check every run with an event holds at most one sync."""
    handled: dict[int, list[object]] = {}
    for when, message in sent:
        index = next((i for i, run in enumerate(runs) if run >= when), len(runs))
        handled.setdefault(index, []).append(message)
    for messages in handled.values():
        syncs = sum(isinstance(m, SimTimeSync_pb2.SimTimeSync) for m in messages)
        events = sum(not isinstance(m, SimTimeSync_pb2.SimTimeSync) for m in messages)
        if events:
            assert syncs <= 1, messages


def _play(g: RefireGuard, rng: random.Random, event_rate: float) -> list[tuple[float, object]]:
    """A world stepping at 60 Hz with a sync after every other step and random events, polled
    every 5 ms for 20 s."""
    sent: list[tuple[float, object]] = []
    now, t = 0.0, 0.0
    while now < 20.0:
        t += 1 / 60
        batch: list[object] = [sync(t)] if rng.random() < 0.5 else []
        if rng.random() < event_rate / 10 or abs(now - 1.0) < 0.0025:
            batch = [sync(t), add_base()]
        g.push(batch, now)  # type: ignore[arg-type]
        sent += [(now, m) for m in g.release(now)]
        now += 0.005
    return sent


def _runs(rng: random.Random, max_stall: float) -> list[float]:
    """Run times of a refbox whose 40 ms cycles sometimes stall up to ``max_stall``."""
    runs, t = [], 0.0
    while t < 25.0:
        t += CYCLE_PERIOD + (rng.uniform(0, max_stall) if rng.random() < 0.2 else 0.0)
        runs.append(t)
    return runs


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    event_rate=st.floats(0.05, 0.5),
    max_stall=st.floats(0.0, 0.39),
)
def test_no_event_shares_a_run_with_two_syncs_while_stalls_stay_under_twice_the_gap(
    seed: int, event_rate: float, max_stall: float
) -> None:
    rng = random.Random(seed)
    g = RefireGuard(gap=0.2)
    sent = _play(g, rng, event_rate)
    assert g.stats.events > 0
    _runs_hold_at_most_one_sync_per_event(sent, _runs(rng, max_stall))


def test_the_check_can_fail_a_guard_of_no_gap_lets_two_syncs_into_a_stalled_run() -> None:
    rng = random.Random(1)
    sent = _play(RefireGuard(gap=0.0), rng, 0.5)
    try:
        _runs_hold_at_most_one_sync_per_event(sent, _runs(rng, 0.3))
    except AssertionError:
        return
    raise AssertionError("two syncs in an event's run went unnoticed")
