"""Clock master: paced modes, lockstep barrier and bit-identical lockstep runs."""

from __future__ import annotations

import math

from sim_harness import make_world

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub
from physics_sim.config import CameraConfig
from wireformat.msgs.llsf_msgs import SimTimeSync_pb2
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
    assert 18 <= len(syncs) <= 22  # 10 Hz of simulated time
    assert syncs[-1].real_time_factor == 4.0 and not syncs[-1].paused
    hub.poll(200.0)  # a long stall: the hub drops time instead of bursting
    assert hub.stats.slips == 1
    assert hub.world.time < 3.0


def test_protocol_errors_are_counted_not_raised() -> None:
    hub = _hub(ClockMode.PACED)
    sid = hub.connect()
    hub.receive(sid, L.SimDriveCommand(vx=1, vy=0, omega=0))  # before hello
    assert hub.stats.protocol_errors == 1
