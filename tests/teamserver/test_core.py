"""The I/O-free core: messages in, messages out, on an injected time."""

from __future__ import annotations

from teamserver.clock import MatchClock
from teamserver.core import TeamCore
from teamserver.dispatch import TaskStatus
from teamserver.events import (
    DecisionMade,
    ObservationAccepted,
    ReportListed,
    ReportSent,
    TaskAssigned,
)
from teamserver.knowledge import MachineSighting
from teamserver.store.memory import MemoryRecord
from teamserver.store.resume import Snapshot, StoredTask
from teamserver.tasks import TaskKind, TaskSpec
from tests.support.team_core import (
    GS,
    beacon,
    core,
    game_state,
    tasks,
)
from wireformat.msgs.llsf_msgs import (
    MachineInfo_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RingInfo_pb2,
)
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs


def test_exploration_tasks_go_to_beaconing_robots_swapped_zones_first() -> None:
    c = core()
    for r in (1, 2):
        c.robot_connected(r, 0.0)
        c.on_robot(r, beacon(r), 0.0)
    sent = tasks(c.tick(0.0))
    assert {r: m.exploreTask.zoneId for r, m in sent.items()} == {1: "Z22", 2: "Z24"}
    assert sent[1].teamColor == 0 and sent[1].robotId == 1


def test_the_field_belief_goes_to_all_robots_on_change_and_every_second() -> None:
    c = core()
    assert [type(m).__name__ for m in c.tick(0.0).to_all_robots] == ["TeamFieldBelief"]
    assert c.tick(0.5).to_all_robots == []  # nothing changed
    c.on_robot(1, obs.MachineObservation(
        teamColor=0, observationId=1, robotId=1, machineName="C-BS", machineZone=9,  # type: ignore[arg-type]
        machineZoneConfidence=0.9,
    ), 0.6)  # fmt: skip
    [belief] = c.tick(0.6).to_all_robots
    assert [m.name for m in belief.machines] == ["C-BS", "M-BS"]  # type: ignore[attr-defined]
    assert c.tick(1.0).to_all_robots == []
    assert c.tick(1.6).to_all_robots  # once a second anyway


def test_no_task_outside_a_running_phase() -> None:
    c = core()
    c.on_refbox(game_state(GS.EXPLORATION, 1.0, GS.PAUSED), 1.0)
    c.robot_connected(1, 1.0)
    c.on_robot(1, beacon(1), 1.0)
    assert tasks(c.tick(1.0)) == {}
    c.on_refbox(game_state(GS.EXPLORATION, 1.0), 1.0)
    assert tasks(c.tick(1.0))


def test_observations_are_acknowledged_only_after_the_commit_and_reports_repeat() -> None:
    store = MemoryRecord()
    c = core(store)
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    c.tick(0.0)
    for oid in range(1, 4):
        c.on_robot(1, obs.MachineObservation(
            teamColor=0, observationId=oid, robotId=1, machineName="C-BS", machineZone=9,  # type: ignore[arg-type]
            machineZoneConfidence=0.9,
        ), 0.5)  # fmt: skip
    c.on_robot(1, obs.LightObservation(
        teamColor=0, observationId=4, robotId=1, machineName="M-BS", machineZone=21, red=0,  # type: ignore[arg-type]
        yellow=1, green=0, confidence=0.9,
    ), 0.5)  # fmt: skip
    out = c.tick(0.5)
    assert not [m for _r, m in out.to_robots if isinstance(m, obs.TeamLinkAck)]
    [report] = [m for m in out.to_refbox if isinstance(m, MachineReport_pb2.MachineReport)]
    assert [(e.name, e.zone, e.type) for e in report.machines] == [("C-BS", 9, "BStype01")]
    store.commit()
    acks = [m for _r, m in c.tick(0.6).to_robots if isinstance(m, obs.TeamLinkAck)]
    assert [list(a.observationIds) for a in acks] == [[1, 2, 3, 4]]
    # re-sent every second until MachineReportInfo lists it and it went out three times
    assert not [m for m in c.tick(1.0).to_refbox if isinstance(m, MachineReport_pb2.MachineReport)]
    assert [m for m in c.tick(1.5).to_refbox if isinstance(m, MachineReport_pb2.MachineReport)]
    c.on_refbox(MachineReport_pb2.MachineReportInfo(reported_machines=["C-BS"], team_color=0), 1.6)  # type: ignore[arg-type]
    assert [m for m in c.tick(2.5).to_refbox if isinstance(m, MachineReport_pb2.MachineReport)]
    assert not [m for m in c.tick(3.5).to_refbox if isinstance(m, MachineReport_pb2.MachineReport)]
    # a re-sent observation is acknowledged again but not counted twice
    c.on_robot(1, obs.MachineObservation(
        teamColor=0, observationId=1, robotId=1, machineName="C-BS", machineZone=9,  # type: ignore[arg-type]
        machineZoneConfidence=0.9,
    ), 4.0)  # fmt: skip
    assert c.kb.zones[9].counts["C-BS"] == 3
    assert len(store.of(ReportSent)) == 1 and store.of(ReportListed) == [ReportListed("C-BS", 1.6)]


def production_messages(c: TeamCore, t: float, game_time: float | None = None) -> None:
    c.on_refbox(game_state(GS.PRODUCTION, t if game_time is None else game_time), t)
    info = MachineInfo_pb2.MachineInfo(team_color=0)  # type: ignore[arg-type]
    for name, zone in (
        ("C-BS", 9),
        ("C-DS", 4),
        ("C-CS1", 24),
        ("C-CS2", 2),
        ("C-RS1", 3),
        ("C-RS2", 22),
    ):
        m = info.machines.add(name=name, type=name[2:4], state="IDLE", zone=zone, team_color=0)  # type: ignore[arg-type]
        if name == "C-RS1":
            m.ring_colors.extend([1, 3])  # type: ignore[list-item]
    c.on_refbox(info, t)
    rings = RingInfo_pb2.RingInfo()
    for color, cost in ((1, 2), (2, 1), (3, 0), (4, 0)):
        rings.rings.add(ring_color=color, raw_material=cost)  # type: ignore[arg-type]
    c.on_refbox(rings, t)
    orders = OrderInfo_pb2.OrderInfo()
    orders.orders.add(
        id=1, complexity=0, base_color=2, cap_color=2, quantity_requested=1,  # type: ignore[arg-type]
        quantity_delivered_cyan=0, quantity_delivered_magenta=0, delivery_period_begin=0,
        delivery_period_end=900, delivery_gate=2,
    )  # fmt: skip
    c.on_refbox(orders, t)


def test_production_cancels_exploration_work_and_prepares_until_the_machine_shows_it_took() -> None:
    c = core()
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    [explore] = tasks(c.tick(0.0)).values()
    production_messages(c, 10.0)
    assert c.kb.certain["C-RS2"] == 22 and c.kb.certain["M-RS2"] == 10
    c.on_robot(1, beacon(1), 10.0)
    out = c.tick(10.0)
    assert [m.taskId for _r, m in out.to_robots if isinstance(m, prs.PrsTask) and m.cancel] == [
        explore.taskId
    ]
    [task] = tasks(out).values()
    assert task.HasField("prepareCapTask") and task.prepareCapTask.cap_station == "C-CS1"
    [prepare] = [m for m in out.to_refbox if isinstance(m, MachineInstructions_pb2.PrepareMachine)]
    assert prepare.machine == "C-CS1" and prepare.instruction_cs.operation == 1

    def prepares(t: float) -> list[MachineInstructions_pb2.PrepareMachine]:
        out = c.tick(t).to_refbox
        return [m for m in out if isinstance(m, MachineInstructions_pb2.PrepareMachine)]

    def cs1(state: str, t: float) -> None:
        info = MachineInfo_pb2.MachineInfo(team_color=0)  # type: ignore[arg-type]
        info.machines.add(name="C-CS1", type="CS", state=state, zone=24, team_color=0)  # type: ignore[arg-type]
        c.on_refbox(info, t)

    assert prepares(11.5) == []  # no evidence that it did not take: no blind re-send
    cs1("IDLE", 11.6)  # a MachineInfo after the send still shows it IDLE: it was lost
    assert [p.machine for p in prepares(11.7)] == ["C-CS1"]
    assert prepares(12.8) == []  # the same evidence does not count twice
    cs1("PREPARED", 12.9)
    cs1("IDLE", 14.0)  # took (and the machine cycled): never again
    assert prepares(15.5) == []


def test_restore_replays_observations_and_never_reports_twice() -> None:
    snap = Snapshot(
        sightings=[(1, i, MachineSighting(1, 9, "C-BS")) for i in range(1, 5)],
        max_arrival=4,
        reports=[("C-BS", 9, None)],
        unlisted_reports=[("C-BS", 9, None)],
        tasks=[
            StoredTask(
                7,
                2,
                "exploration",
                TaskSpec(TaskKind.EXPLORE, zone=22),
                "Z22",
                "swapped",
                None,
                [],
                3.0,
                TaskStatus.RUNNING,
            )
        ],
        max_task_id=7,
    )
    c = core()
    c.restore(snap, 0.0)
    assert c.kb.zones[9].counts["C-BS"] == 4 and (1, 3) in c.seen
    assert c.exploration.reports(0.0) == []  # the zone went out before the restart
    [again] = [m for m in c.tick(0.0).to_refbox if isinstance(m, MachineReport_pb2.MachineReport)]
    assert [(e.name, e.zone, e.HasField("type")) for e in again.machines] == [("C-BS", 9, False)]
    assert c.kb.zones[22].state.value == "SCHEDULED"
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    [(_robot, task)] = tasks(c.tick(0.0)).items()
    assert task.taskId == 8 and task.exploreTask.zoneId == "Z24"  # Z22 is still robot 2's
    c.on_robot(2, beacon(2), 0.5)
    c.robot_connected(2, 0.5)
    c.on_robot(2, prs.PrsTask(teamColor=0, taskId=7, robotId=2, executionResult=1), 0.5)  # type: ignore[arg-type]
    assert c.dispatcher.tasks[7].status.value == "succeeded"  # the task in flight is resolved


def test_match_clock_is_continuous_across_phases_and_extrapolates_boundedly() -> None:
    wall = [100.0]
    clock = MatchClock(wall=lambda: wall[0], rate=1.0, max_extrapolation=2.0)
    assert clock.update(GS.SETUP, 250.0, True) == 0.0  # starts at the first GameState
    wall[0] = 101.0
    assert clock.update(GS.SETUP, 251.0, True) == 1.0
    wall[0] = 101.5
    assert clock.now() == 1.5
    wall[0] = 110.0
    assert clock.now() == 3.0  # at most 2 s beyond the latest GameState
    assert clock.update(GS.EXPLORATION, 0.5, True) == 3.0  # never backwards
    wall[0] = 111.0
    assert clock.update(GS.EXPLORATION, 1.5, False) == 3.0
    wall[0] = 120.0
    assert clock.now() == 3.0  # paused: no extrapolation


def test_a_resend_before_the_commit_is_acknowledged_only_with_the_commit() -> None:
    store = MemoryRecord()
    c = core(store)
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    [task] = tasks(c.tick(0.0)).values()
    seen = obs.MachineObservation(
        teamColor=0, observationId=9, robotId=1, machineName="C-BS", machineZone=9,  # type: ignore[arg-type]
        machineZoneConfidence=0.9,
    )  # fmt: skip
    result = prs.PrsTask(teamColor=0, taskId=task.taskId, robotId=1, executionResult=1)  # type: ignore[arg-type]
    for _ in range(2):  # the robot reconnected and sent both again before the commit
        c.on_robot(1, seen, 0.1)
        c.on_robot(1, result, 0.1)

    def acks() -> tuple[list[int], list[int]]:
        out = [m for _r, m in c.tick(0.2).to_robots if isinstance(m, obs.TeamLinkAck)]
        return [o for a in out for o in a.observationIds], [t for a in out for t in a.resultTaskIds]

    assert acks() == ([], [])
    store.commit()
    assert acks() == ([9, 9], [task.taskId, task.taskId])


def test_match_clock_goes_on_from_production_into_post_game() -> None:
    """The referee box resets the game time only on entering EXPLORATION or PRODUCTION: at
    POST_GAME it keeps the production time, which must not be counted twice."""
    wall = [0.0]
    clock = MatchClock(wall=lambda: wall[0], rate=1.0, max_extrapolation=2.0)
    clock.update(GS.EXPLORATION, 0.0, True)
    wall[0] = 1.0
    clock.update(GS.PRODUCTION, 0.0, True)
    wall[0] = 901.0
    assert clock.update(GS.PRODUCTION, 900.0, True) == 900.0
    wall[0] = 901.5
    assert clock.update(GS.POST_GAME, 900.5, False) == 900.5


def test_a_resumed_match_clock_goes_on_from_where_the_store_left_it() -> None:
    """A teamserver restarted 60 s into production (exploration was 240 s): its clock goes on
    from 300 s, not from 0, and counts on across the next phase."""
    wall = [0.0]
    clock = MatchClock(wall=lambda: wall[0], rate=1.0, max_extrapolation=2.0)
    clock.resume(GS.PRODUCTION, 60.0, 300.0)
    assert clock.now() == 300.0
    wall[0] = 3.0
    assert clock.update(GS.PRODUCTION, 63.0, True) == 303.0
    wall[0] = 4.0
    assert clock.update(GS.POST_GAME, 63.5, False) == 303.5


def test_match_clock_learns_the_speed_of_game_time() -> None:
    wall = [0.0]
    clock = MatchClock(wall=lambda: wall[0], rate=1.0, max_extrapolation=2.0)
    for i in range(0, 25):  # GameState every 0.125 wall s, 1 game s apart: 8x
        wall[0] = i * 0.125
        clock.update(GS.EXPLORATION, float(i), True)
    assert abs(clock.rate - 8.0) < 1e-9
    wall[0] += 0.1
    assert abs(clock.now() - (24.0 + 0.8)) < 1e-9


def test_production_decides_on_production_time_after_an_exploration_phase() -> None:
    c = core()
    c.robot_connected(1, 0.0)
    c.on_refbox(game_state(GS.EXPLORATION, 0.0), 0.0)
    c.on_refbox(game_state(GS.EXPLORATION, 240.0), 240.0)
    production_messages(c, 240.0, game_time=0.0)  # the referee box's clock restarts at 0
    orders = OrderInfo_pb2.OrderInfo()
    orders.orders.add(
        id=2, complexity=0, base_color=1, cap_color=2, quantity_requested=1,  # type: ignore[arg-type]
        quantity_delivered_cyan=0, quantity_delivered_magenta=0, delivery_period_begin=0,
        delivery_period_end=300, delivery_gate=1,
    )  # fmt: skip
    c.on_refbox(orders, 240.0)
    assert 239.0 <= c.production.epoch <= 241.0
    c.on_robot(1, beacon(1), 250.0)
    [task] = tasks(c.tick(250.0)).values()  # production time 10: order 2 can be on time
    assert task.HasField("prepareCapTask")
    [product] = c.production.products
    assert product.order.id == 2


def test_the_core_tells_its_record_what_happened_in_domain_terms() -> None:
    """A task assigned with the decision and its reason, an observation with the pose and the
    robot's wall clock it came with: events, not rows."""
    record = MemoryRecord()
    c = core(record)
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    [task] = tasks(c.tick(0.0)).values()
    [assigned] = record.of(TaskAssigned)
    assert (assigned.task_id, assigned.robot, assigned.scheduler) == (task.taskId, 1, "exploration")
    [decided] = [d for d in record.of(DecisionMade) if d.kind == "task"]
    assert decided.reason == assigned.decision.reason and decided.task_id == task.taskId
    seen = obs.MachineObservation(
        teamColor=0, observationId=3, robotId=1, machineName="C-BS", machineZone=9,  # type: ignore[arg-type]
        machineZoneConfidence=0.9,
    )  # fmt: skip
    seen.pose.x, seen.pose.y, seen.pose.ori = 1.0, 2.0, 0.5
    seen.observationTimeAbsolut.sec, seen.observationTimeAbsolut.nsec = 1_700_000_000, 500_000_000
    c.on_robot(1, seen, 0.5)
    [accepted] = record.of(ObservationAccepted)
    assert accepted.sighting == MachineSighting(1, 9, "C-BS", 0.9, 0.0, (1.0, 2.0, 0.5))
    assert (accepted.arrival, accepted.observation_id, accepted.pose) == (1, 3, (1.0, 2.0, 0.5))
    assert accepted.robot_wall_time == 1_700_000_000.5
