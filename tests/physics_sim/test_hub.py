"""Clock master: paced modes, lockstep barrier and bit-identical lockstep runs."""

from __future__ import annotations

import math

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub
from physics_sim.config import CameraConfig
from tests.support.sim_harness import FAST_STATIONS, info, machine_msg, make_world
from wireformat.msgs.llsf_msgs import MachineCommands_pb2, SimTimeSync_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L


def _hub(mode: ClockMode, **kw: object) -> SimulationHub:
    cfg = SimConfig(seed=11, camera=CameraConfig(enabled=True))
    return SimulationHub(make_world(cfg), HubConfig(mode=mode, **kw))  # type: ignore[arg-type]


def _lockstep_run(ticks: int, order: list[int]) -> dict[int, list[bytes]]:
    hub = _hub(ClockMode.LOCKSTEP, expected_robots=2)
    sids = [hub.connect(), hub.connect()]
    hellos = {
        0: L.SimRobotHello(team_color=0, robot_number=1),
        1: L.SimRobotHello(team_color=1, robot_number=1),
    }
    for i in order:  # connection order must not matter
        hub.receive(sids[i], hellos[i])
    log: dict[int, list[bytes]] = {0: [], 1: []}  # what each robot receives, in order
    for tick in range(ticks):
        assert hub.poll(0.0) is None
        for sid, m in hub.drain_robot_messages():
            log[sids.index(sid)].append(m.SerializeToString())
        for i in order:
            sid = sids[i]
            vx = 0.4 + 0.1 * math.sin(tick / 5 + i)
            hub.receive(sid, L.SimDriveCommand(vx=vx, vy=0.1 * i, omega=0.3 * math.cos(tick / 7)))
            hub.receive(sid, L.SimTickAck(tick=hub.tick))
    return log


def test_lockstep_waits_for_every_robot() -> None:
    hub = _hub(ClockMode.LOCKSTEP, expected_robots=2)
    a, b = hub.connect(), hub.connect()
    hub.receive(a, L.SimRobotHello(team_color=0, robot_number=1))
    hub.poll(0.0)
    assert hub.world.clock.steps == 0  # one robot of two: no start
    hub.receive(b, L.SimRobotHello(team_color=0, robot_number=2))
    hub.poll(0.0)
    assert hub.tick == 1 and hub.world.clock.steps == 3
    ticks = [m for _, m in hub.drain_robot_messages() if isinstance(m, L.SimTick)]
    assert [t.tick for t in ticks] == [1, 1]
    hub.receive(a, L.SimTickAck(tick=1))
    hub.poll(0.0)
    assert hub.tick == 1  # b has not answered
    hub.receive(b, L.SimTickAck(tick=1))
    hub.poll(0.0)
    assert hub.tick == 2
    hub.disconnect(b)  # a robot that leaves no longer holds the world back
    hub.receive(a, L.SimTickAck(tick=2))
    hub.poll(0.0)
    assert hub.tick == 3


def test_a_robot_that_joins_a_running_lockstep_game_gets_the_open_tick() -> None:
    hub = _hub(ClockMode.LOCKSTEP, expected_robots=2)
    a, b = hub.connect(), hub.connect()
    hub.receive(a, L.SimRobotHello(team_color=0, robot_number=1))
    hub.receive(b, L.SimRobotHello(team_color=0, robot_number=2))
    hub.poll(0.0)
    for sid in (a, b):
        hub.receive(sid, L.SimTickAck(tick=1))
    hub.poll(0.0)
    assert hub.tick == 2
    hub.drain_robot_messages()
    hub.disconnect(b)  # robot 2 crashed during tick 2; its agent comes back
    c = hub.connect()
    hub.receive(c, L.SimRobotHello(team_color=0, robot_number=2))
    to_c = [m for sid, m in hub.drain_robot_messages() if sid == c]
    assert isinstance(to_c[0], L.SimRobotWelcome) and isinstance(to_c[-1], L.SimTick)
    assert to_c[-1].tick == 2 and to_c[-1].sim_time.sec * 10**9 + to_c[-1].sim_time.nsec == (
        hub.world.time_ns
    )
    hub.receive(a, L.SimTickAck(tick=2))
    hub.poll(0.0)
    assert hub.tick == 2  # the barrier waits for the robot that joined
    hub.receive(c, L.SimTickAck(tick=2))
    hub.poll(0.0)
    assert hub.tick == 3


def test_lockstep_runs_are_bit_identical() -> None:
    first = _lockstep_run(40, [0, 1])
    second = _lockstep_run(40, [1, 0])
    assert len(first[0]) > 80  # welcome, 40 ticks, 40 frames, images
    assert first == second
    assert first[0] != first[1]


def test_paced_mode_follows_wall_time_and_syncs_the_refbox() -> None:
    hub = _hub(ClockMode.PACED, speed=4.0)
    deadline = hub.poll(100.0)
    assert deadline is not None
    hub.poll(100.5)  # half a wall second at 4x: two simulated seconds
    assert math.isclose(hub.world.time, 2.0, abs_tol=0.02)
    syncs = [m for m in hub.drain_refbox_messages() if isinstance(m, SimTimeSync_pb2.SimTimeSync)]
    # no acknowledgements (a real refbox): one sync for the poll, with the newest time
    assert [(s.sim_time.sec, s.sim_time.nsec) for s in syncs] == [(2, 0)]
    assert syncs[-1].real_time_factor == 4.0 and not syncs[-1].paused
    hub.poll(200.0)  # a long stall: the hub drops time instead of bursting
    assert hub.stats.slips == 1
    assert hub.world.time < 3.0


def test_protocol_errors_are_counted_not_raised() -> None:
    hub = _hub(ClockMode.PACED)
    sid = hub.connect()
    hub.receive(sid, L.SimDriveCommand(vx=1, vy=0, omega=0))  # before hello
    assert hub.stats.protocol_errors == 1


def _bs_processing() -> object:
    m = machine_msg("C-BS", "PROCESSING")
    m.instruction_bs.side = 2  # type: ignore[assignment]  # OUTPUT
    m.instruction_bs.color = 3  # type: ignore[assignment]  # SILVER
    return info(m)


def _station_hub(**kw: object) -> SimulationHub:
    """A paced hub whose base station dispenses in exactly 1 s."""
    world = make_world(SimConfig(seed=11, stations=FAST_STATIONS))
    return SimulationHub(world, HubConfig(mode=ClockMode.PACED, **kw))  # type: ignore[arg-type]


def _echo(hub: SimulationHub, step: int) -> None:
    t = step * 1_000_000_000 // hub.world.clock.rate_hz
    hub.on_refbox_time(t)


def _delivered_at(hub: SimulationHub, extra_steps: int) -> int:
    """Step the hub's world until the base station reports DELIVERED; returns that step."""
    for _ in range(extra_steps):
        hub.world.step()
    for _ in range(200):
        hub._apply_inputs()
        hub._step(0.0, last=True)
        for m in hub.drain_refbox_messages():
            if isinstance(m, MachineCommands_pb2.SetMachineState):
                return hub.world.clock.steps
    raise AssertionError("no DELIVERED")


def test_machine_info_acts_as_of_the_refbox_tick_that_sent_it() -> None:
    """The emulator's MachineInfo comes before its echo of the sync it was sent in: the
    stations act as of that sync's time, however far the world has run on since."""
    finished = []
    for lead in (0, 1, 3):
        hub = _station_hub(speed=10.0)
        for _ in range(12):
            hub.world.step()
        _echo(hub, 11)  # the referee box acknowledges...
        hub.on_machine_info(_bs_processing())  # ...sends the change in its tick at step 12
        assert hub._machine_info == []  # waits for the stamp
        _echo(hub, 12)
        finished.append(_delivered_at(hub, lead))
    assert finished[0] == finished[1] == finished[2] == 12 + 60  # 1 s at 60 Hz


def test_machine_info_without_acknowledgements_applies_on_arrival() -> None:
    hub = _station_hub(speed=10.0)
    for _ in range(12):
        hub.world.step()
    hub.on_machine_info(_bs_processing())  # a real refbox: no echo, no stamp
    assert _delivered_at(hub, 2) == 14 + 60
    hub = _station_hub(speed=10.0)
    _echo(hub, 0)
    hub.on_machine_info(_bs_processing())
    hub.refbox_lost()  # the link dropped before the stamp: applied as it is
    assert _delivered_at(hub, 12) == 12 + 60


def test_refbox_reports_follow_the_sync_of_their_own_step() -> None:
    """Several steps in one poll: each report comes right after the sync of the step that made
    it, so the referee box stamps it with that step's time."""
    hub = _station_hub(speed=math.inf, time_sync_hz=60.0)
    hub.on_machine_info(_bs_processing())
    out = []
    while not any(isinstance(m, MachineCommands_pb2.SetMachineState) for m in out):
        hub.poll(0.0)
        out += hub.drain_refbox_messages()
    i = next(i for i, m in enumerate(out) if isinstance(m, MachineCommands_pb2.SetMachineState))
    sync = out[i - 1]
    assert isinstance(sync, SimTimeSync_pb2.SimTimeSync)
    assert sync.sim_time.sec * 1_000_000_000 + sync.sim_time.nsec == 1_000_000_000  # step 60


def test_paced_with_a_robot_lead_bound_waits_for_the_slowest_robot() -> None:
    """Paced at 10x with a lead of 3 steps: however late a robot answers in wall time, the
    world is never more than 3 steps ahead of it; the welcome asks it to answer SimTicks."""
    hub = _hub(ClockMode.PACED, speed=10.0, robot_max_lead=3, refbox_barrier=False)
    a, b = hub.connect(), hub.connect()
    hub.receive(a, L.SimRobotHello(team_color=0, robot_number=1))
    hub.receive(b, L.SimRobotHello(team_color=0, robot_number=2))
    welcomes = [m for _, m in hub.drain_robot_messages() if isinstance(m, L.SimRobotWelcome)]
    assert [(w.lockstep, w.paced_acks) for w in welcomes] == [(False, True), (False, True)]
    hub.poll(0.0)
    hub.poll(0.1)  # a tenth of a wall second later: 60 steps due, 3 allowed
    assert hub.world.clock.steps == 3 and hub.tick == 3 and hub.blocked_on_robots
    out = hub.drain_robot_messages()
    ticks = [m.tick for sid, m in out if isinstance(m, L.SimTick) and sid == a]
    assert ticks == [1, 2, 3]  # one per step, after that step's data
    kinds = [type(m).__name__ for sid, m in out if sid == a]
    assert kinds[-1] == "SimTick" and "SimSensorFrame" in kinds
    hub.receive(a, L.SimTickAck(tick=3))
    hub.poll(0.101)
    assert hub.world.clock.steps == 3  # b has not answered
    hub.receive(b, L.SimTickAck(tick=2))
    hub.poll(0.102)
    assert hub.world.clock.steps == 5 and hub.tick == 5  # b acknowledged 2: up to 2 + 3
    hub.disconnect(b)
    hub.receive(a, L.SimTickAck(tick=5))
    hub.poll(0.103)
    assert hub.tick == 8


def test_paced_without_a_robot_lead_bound_leaves_robots_behind() -> None:
    hub = _hub(ClockMode.PACED, speed=10.0, refbox_barrier=False)
    a = hub.connect()
    hub.receive(a, L.SimRobotHello(team_color=0, robot_number=1))
    (welcome,) = [m for _, m in hub.drain_robot_messages() if isinstance(m, L.SimRobotWelcome)]
    assert not welcome.lockstep and not welcome.paced_acks
    hub.poll(0.0)
    hub.poll(0.5)
    assert hub.world.clock.steps >= 290 and not hub.blocked_on_robots
    assert not any(isinstance(m, L.SimTick) for _, m in hub.drain_robot_messages())
