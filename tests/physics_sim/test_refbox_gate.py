"""The start of a referee box link, on an injected wall clock: what the GameState must show
before the simulator sends its clock, and when it refuses."""

from __future__ import annotations

import math

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub
from physics_sim.refbox_gate import GateConfig, GateState
from tests.support.refbox_standin import RealRefboxTime, game_state
from tests.support.sim_harness import make_world
from wireformat.msgs.llsf_msgs import GameState_pb2, SimTimeSync_pb2

GS = GameState_pb2.GameState


def _hub(**gate: bool | None) -> SimulationHub:
    config = HubConfig(mode=ClockMode.PACED, speed=1.0, gate=GateConfig(**gate))
    return SimulationHub(make_world(SimConfig(seed=3)), config)


def _syncs(hub: SimulationHub) -> list[int]:
    return [
        m.sim_time.sec * 1_000_000_000 + m.sim_time.nsec
        for m in hub.drain_refbox_messages()
        if isinstance(m, SimTimeSync_pb2.SimTimeSync)
    ]


def _run(hub: SimulationHub, start: float, end: float) -> None:
    now = start
    while now < end:
        deadline = hub.poll(now)
        now = max(now + 0.001, deadline if deadline is not None else now)


def test_nothing_goes_out_before_the_game_state_and_the_world_waits() -> None:
    hub = _hub()
    hub.refbox_connected(0.0)
    _run(hub, 0.0, 2.9)
    assert _syncs(hub) == [] and hub.world.clock.steps == 0
    hub.on_game_state(game_state(GS.PRE_GAME, GS.WAIT_START, 0.0), 2.9)
    hub.poll(2.9)
    assert _syncs(hub) == [0]  # the first sync at once, then the echo decides
    assert hub.gate.state is GateState.AWAIT_ECHO and hub.world.clock.steps == 0
    hub.on_refbox_time(0)
    _run(hub, 2.9, 3.2)
    assert hub.gate.state is GateState.OPEN and hub.world.clock.steps > 0


def test_a_stopped_simulators_running_game_is_refused_without_a_single_sync() -> None:
    hub = _hub()
    hub.refbox_connected(0.0)
    frozen = game_state(GS.PRODUCTION, GS.RUNNING, 5.2)
    hub.on_game_state(frozen, 0.5)
    _run(hub, 0.5, 1.5)
    assert hub.refusal is None  # one GameState cannot tell frozen from running
    hub.on_game_state(frozen, 1.5)
    _run(hub, 1.5, 10.0)
    assert _syncs(hub) == [] and hub.world.clock.steps == 0
    assert hub.refusal is not None
    assert "PRODUCTION at game time 5.2 s" in hub.refusal and "rcll referee pause" in hub.refusal


def test_a_second_game_state_that_never_comes_refuses_too() -> None:
    hub = _hub()
    hub.refbox_connected(0.0)
    hub.on_game_state(game_state(GS.EXPLORATION, GS.RUNNING, 30.0), 0.5)
    _run(hub, 0.5, 4.0)
    assert hub.refusal is not None and _syncs(hub) == []


def test_safe_game_states_open_the_link() -> None:
    cases = [
        [game_state(GS.PRODUCTION, GS.PAUSED, 5.2)],  # paused: the refbox follows any clock
        [game_state(GS.POST_GAME, GS.PAUSED, 900.0)],
        [game_state(GS.SETUP, GS.RUNNING, 0.0)],  # no simulator drove this game yet
        [game_state(GS.SETUP, GS.RUNNING, 12.0), game_state(GS.SETUP, GS.RUNNING, 13.0)],
    ]
    for states in cases:
        hub = _hub()
        hub.refbox_connected(0.0)
        for i, msg in enumerate(states):
            hub.on_game_state(msg, float(i))
        hub.poll(float(len(states)))
        assert _syncs(hub) == [0], states
        assert hub.refusal is None


def test_a_reconnect_goes_on_from_our_own_clock() -> None:
    hub = _hub()
    hub.refbox_connected(0.0)
    hub.on_game_state(game_state(GS.PRE_GAME, GS.WAIT_START, 0.0), 0.0)
    _run(hub, 0.0, 4.0)  # echo timeout, then 2 s of world
    before = _syncs(hub)[-1]
    hub.refbox_lost()
    _run(hub, 4.0, 5.0)  # the world goes on without the referee box
    hub.drain_refbox_messages()
    hub.refbox_connected(5.0)
    hub.on_game_state(game_state(GS.PRODUCTION, GS.RUNNING, 42.0), 5.1)  # frozen at our time
    hub.poll(5.1)
    (first,) = _syncs(hub)
    assert hub.refusal is None and first >= before and first == hub.world.clock.time_ns


def test_a_refbox_without_game_state_gets_the_clock_after_the_timeout() -> None:
    hub = _hub()
    hub.refbox_connected(0.0)
    hub.poll(2.99)
    assert _syncs(hub) == []
    hub.poll(3.0)
    assert _syncs(hub) == [0]


def test_a_fresh_refbox_gets_the_clock_at_once() -> None:
    hub = _hub(check_game_clock=False)
    hub.refbox_connected(0.0)
    hub.poll(0.0)
    assert _syncs(hub) == [0]


def test_the_standin_applies_a_backward_step_as_the_real_refbox_does() -> None:
    """What issue 14 saw: PRODUCTION at 5.2 s, a new simulator's clock at 0 -> -280.5 s."""
    core = RealRefboxTime(phase=GS.PRODUCTION, state=GS.RUNNING, game_time=5.2, now=285.7)
    core.tick(0.0)
    assert core.game_time == 5.2  # a stopped simulator: the game stands
    core.on_sync(SimTimeSync_pb2.SimTimeSync(real_time_factor=1.0, paused=False))
    core.tick(0.04)
    assert math.isclose(core.game_time, -280.5) and core.went_back


def test_a_referee_box_known_to_echo_is_waited_for_however_late_the_echo() -> None:
    """Told that the referee box echoes, the world waits for the echo however long a loaded
    machine takes: no wall-clock timeout decides whether the barrier holds."""
    hub = _hub(check_game_clock=False, echoes=True)
    hub.refbox_connected(0.0)
    _run(hub, 0.0, 60.0)  # a minute without the echo
    assert _syncs(hub) == [0]  # one first sync, not one per poll
    assert hub.gate.state is GateState.AWAIT_ECHO and hub.world.clock.steps == 0
    hub.on_refbox_time(0)
    _run(hub, 60.0, 60.2)
    assert hub.gate.state is GateState.OPEN and hub.world.clock.steps > 0


def test_a_referee_box_known_not_to_echo_is_not_waited_for() -> None:
    hub = _hub(check_game_clock=False, echoes=False)
    hub.refbox_connected(0.0)
    hub.poll(0.0)
    assert _syncs(hub) == [0] and hub.gate.state is GateState.OPEN
    _run(hub, 0.0, 0.2)
    assert hub.world.clock.steps > 0
