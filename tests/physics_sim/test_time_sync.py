"""How often the simulator sends its clock, exactly, on an injected wall clock: per wall second
while the referee box does not acknowledge (a real refbox), per simulated second when it does."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub
from physics_sim.time_sync import TimeSyncPolicy, TimeSyncSchedule
from tests.support.sim_harness import make_world
from wireformat.msgs.llsf_msgs import GameState_pb2, SimTimeSync_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L

PRE_GAME = GameState_pb2.GameState(state=GameState_pb2.GameState.WAIT_START)
PRE_GAME.game_time.sec = 0


def _sync_ns(m: SimTimeSync_pb2.SimTimeSync) -> int:
    return m.sim_time.sec * 1_000_000_000 + m.sim_time.nsec


def _opened_hub(mode: ClockMode, acked: bool, **kw: object) -> tuple[SimulationHub, float]:
    """A hub whose referee box link went through the gate; returns it and the wall time."""
    hub = SimulationHub(make_world(SimConfig(seed=3)), HubConfig(mode=mode, **kw))  # type: ignore[arg-type]
    hub.refbox_connected(0.0)
    hub.on_game_state(PRE_GAME, 0.0)
    hub.poll(0.0)  # the first sync
    (first,) = hub.drain_refbox_messages()
    assert isinstance(first, SimTimeSync_pb2.SimTimeSync) and _sync_ns(first) == 0
    if acked:
        hub.on_refbox_time(0)
        return hub, 0.0
    hub.poll(1.0)
    assert hub.world.clock.steps == 0  # the world waits for the echo...
    hub.poll(2.0)  # ...until the echo timeout
    return hub, 2.0


def _paced_syncs(speed: float, acked: bool, wall: float) -> tuple[list[int], SimulationHub]:
    """Run ``wall`` injected wall seconds, polling when the hub asks (every ms when flat out);
    with ``acked`` every sync is echoed at once, as the emulator does."""
    hub, now = _opened_hub(ClockMode.PACED, acked, speed=speed)
    end, times = now + wall, []
    while now < end:
        deadline = hub.poll(now)
        for m in hub.drain_refbox_messages():
            if isinstance(m, SimTimeSync_pb2.SimTimeSync):
                times.append(_sync_ns(m))
                if acked:
                    hub.on_refbox_time(_sync_ns(m))
        assert deadline is not None
        now = max(deadline, now + 0.001) if not math.isinf(speed) else now + 0.001
    return times, hub


@pytest.mark.parametrize("speed", [1.0, 10.0, math.inf])
def test_a_real_refbox_gets_25_syncs_per_wall_second_at_any_speed(speed: float) -> None:
    times, hub = _paced_syncs(speed, acked=False, wall=4.0)
    assert 4 * 25 - 1 <= len(times) <= 4 * 25 + 2
    assert times == sorted(set(times))  # strictly forward, each a step's end time
    rate = hub.world.clock.rate_hz
    assert all(-(-t * rate // 1_000_000_000) * 1_000_000_000 // rate == t for t in times)
    assert hub.world.time > 3.9 * min(speed, 10.0)  # the world itself is not slowed down
    if not math.isinf(speed):  # the newest time: the last sync is the world's time
        assert times[-1] >= hub.world.clock.time_ns - 1_000_000_000 // 25 * speed


def test_an_acknowledging_refbox_gets_the_rate_of_simulated_time() -> None:
    times, hub = _paced_syncs(10.0, acked=True, wall=1.0)
    steps = hub.world.clock.steps
    assert 599 <= steps <= 601  # 10 simulated seconds
    assert len(times) == steps // 2  # 25 Hz rounded to every 2nd 60 Hz step (30 Hz)
    assert times == [k * 2 * 1_000_000_000 // 60 for k in range(1, len(times) + 1)]


def test_lockstep_against_a_real_refbox_is_limited_per_wall_second_too() -> None:
    hub, now = _opened_hub(ClockMode.LOCKSTEP, acked=False, steps_per_tick=1, time_sync_hz=60.0)
    sid = hub.connect()
    hub.receive(sid, L.SimRobotHello(team_color=0, robot_number=1))
    syncs = 0
    for _ in range(2000):  # a fast robot: a tick every wall millisecond, for 2 s
        now += 0.001
        hub.poll(now)
        hub.drain_robot_messages()
        syncs += sum(
            isinstance(m, SimTimeSync_pb2.SimTimeSync) for m in hub.drain_refbox_messages()
        )
        hub.receive(sid, L.SimTickAck(tick=hub.tick))
    assert hub.tick == 2000
    assert 2 * 25 - 1 <= syncs <= 2 * 25 + 2


def test_lockstep_with_the_emulator_syncs_every_tick_and_waits_for_its_echo() -> None:
    hub, now = _opened_hub(ClockMode.LOCKSTEP, acked=True, steps_per_tick=1, time_sync_hz=60.0)
    sid = hub.connect()
    hub.receive(sid, L.SimRobotHello(team_color=0, robot_number=1))
    hub.drain_robot_messages()  # the welcome
    for tick in range(1, 50):
        hub.poll(now)  # all at one wall instant: no wall limit with acknowledgements
        (sync,) = hub.drain_refbox_messages()
        assert isinstance(sync, SimTimeSync_pb2.SimTimeSync)
        assert _sync_ns(sync) == hub.world.clock.time_ns and hub.tick == tick
        # the robots hear of the tick only once the referee box took its sync
        assert not any(isinstance(m, L.SimTick) for _s, m in hub.drain_robot_messages())
        hub.poll(now)
        assert hub.tick == tick and hub.drain_refbox_messages() == []  # the barrier
        hub.on_refbox_time(_sync_ns(sync))
        hub.poll(now)
        ticks = [m.tick for _s, m in hub.drain_robot_messages() if isinstance(m, L.SimTick)]
        assert ticks == [tick] and hub.tick == tick
        hub.receive(sid, L.SimTickAck(tick=tick))


def test_lockstep_outputs_wait_with_their_tick_for_the_echo() -> None:
    hub, now = _opened_hub(ClockMode.LOCKSTEP, acked=True, steps_per_tick=1, time_sync_hz=60.0)
    sid = hub.connect()
    hub.receive(sid, L.SimRobotHello(team_color=0, robot_number=1))
    hub.drain_robot_messages()  # the welcome
    kinds: list[str] = []
    for tick in range(1, 8):  # frames at 20 Hz: a frame in every third tick
        hub.poll(now)
        (sync,) = hub.drain_refbox_messages()
        assert hub.drain_robot_messages() == []  # the tick's frame waits with its SimTick
        hub.on_refbox_time(_sync_ns(sync))
        hub.poll(now)
        out = [m for s, m in hub.drain_robot_messages() if s == sid]
        assert isinstance(out[-1], L.SimTick) and out[-1].tick == tick  # outputs, then the tick
        kinds += [m.DESCRIPTOR.name for m in out]
        hub.receive(sid, L.SimTickAck(tick=tick))
    assert kinds.count("SimTick") == 7 and kinds.count("SimSensorFrame") >= 2


@settings(max_examples=1000)  # a scheduler, not a codec: 1,000 examples also in CI
@given(
    gaps=st.lists(st.floats(min_value=0.0, max_value=0.2), min_size=1, max_size=200),
    hz=st.sampled_from([5.0, 25.0, 60.0]),
)
def test_no_wall_window_holds_more_than_its_share_plus_two(gaps: list[float], hz: float) -> None:
    schedule = TimeSyncSchedule(TimeSyncPolicy(sim_hz=60.0, wall_hz=hz), 60)
    now, steps, sent = 0.0, 0, []
    for gap in gaps:  # a step boundary after each gap of wall time
        now, steps = now + gap, steps + 1
        if schedule.due(steps, now, acknowledged=False):
            schedule.record(steps, now)
            sent.append(now)
    t, k = np.array(sent), np.arange(len(sent))
    span = t[None, :] - t[:, None]  # window from send i to send j
    count = k[None, :] - k[:, None] + 1
    later = count >= 1
    assert np.all(count[later] <= span[later] * hz + 2 + 1e-9)


def test_the_long_run_average_keeps_the_wall_rate() -> None:
    schedule = TimeSyncSchedule(TimeSyncPolicy(sim_hz=60.0, wall_hz=25.0), 60)
    for steps in range(1, 60 * 100 + 1):  # 100 s of 60 Hz steps at 1x
        now = steps / 60
        if schedule.due(steps, now, acknowledged=False):
            schedule.record(steps, now)
    assert 2499 <= schedule.sent <= 2501  # not the 20/s of "every 3rd step"
