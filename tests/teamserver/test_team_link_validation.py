"""Validation at the team link's edge: what is refused, why, and that the refusal is answered."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest
from google.protobuf.message import Message
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from field_model import Team
from teamserver.events import ObservationAccepted
from teamserver.store.memory import MemoryRecord
from teamserver.team_link import TeamLinkError
from teamserver.team_link_validation import MAX_ID, Refused, check_message
from tests.support.team_core import beacon, core
from tests.support.team_link_strategies import (
    FOCUS_MACHINE,
    FOCUS_ZONE,
    hostile,
    is_finite_belief,
)
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs

R = obs.RefusalReason


def machine(**kw: Any) -> obs.MachineObservation:
    fields: dict[str, Any] = dict(
        teamColor=0, observationId=7, robotId=1, machineName="C-CS1", machineZone=3,
        machineZoneConfidence=0.9,
    )  # fmt: skip
    pose = kw.pop("pose", (2.5, 1.0, 0.0))
    fields.update(kw)
    msg = obs.MachineObservation(**fields)
    if pose is not None:
        msg.pose.x, msg.pose.y, msg.pose.ori = pose
    return msg


def light(**kw: Any) -> obs.LightObservation:
    fields: dict[str, Any] = dict(
        teamColor=0, observationId=8, robotId=1, machineName="C-CS1", machineType="CS",
        machineZone=3, red=1, yellow=0, green=0, confidence=0.8,
    )  # fmt: skip
    fields.update(kw)
    return obs.LightObservation(**fields)


def result(**kw: Any) -> prs.PrsTask:
    fields: dict[str, Any] = dict(
        teamColor=0, taskId=4, robotId=1, executionResult=prs.PrsTask.FAIL
    )
    fields.update(kw)
    return prs.PrsTask(**fields)


def with_beacon(change: Callable[[Any], None]) -> Message:
    b = beacon(1)
    change(b)
    return b


def with_time(msg: obs.MachineObservation, sec: int) -> obs.MachineObservation:
    msg.observationTimeGame.sec = sec
    return msg


NAN, INF = math.nan, math.inf
REFUSED: list[tuple[str, Message, int]] = [
    ("NaN pose", machine(pose=(NAN, 1.0, 0.0)), R.NOT_FINITE),
    ("infinite pose", machine(pose=(INF, 1.0, 0.0)), R.NOT_FINITE),
    ("NaN heading", machine(pose=(1.0, 1.0, NAN)), R.NOT_FINITE),
    ("pose off the field", machine(pose=(1e9, 1e9, 0.0)), R.OUT_OF_FIELD),
    ("pose beyond the margin", machine(pose=(7.6, 1.0, 0.0)), R.OUT_OF_FIELD),
    ("NaN confidence", machine(machineZoneConfidence=NAN), R.NOT_FINITE),
    ("negative confidence", machine(machineZoneConfidence=-0.1), R.OUT_OF_RANGE),
    ("infinite confidence", machine(machineZoneConfidence=INF), R.NOT_FINITE),
    ("confidence above 1", machine(machineZoneConfidence=1.5), R.OUT_OF_RANGE),
    ("id 2^63", machine(observationId=2**63), R.OUT_OF_RANGE),
    ("id 2^64 - 1", machine(observationId=2**64 - 1), R.OUT_OF_RANGE),
    ("unknown machine", machine(machineName="C-XX9"), R.UNKNOWN_MACHINE),
    ("empty machine name", machine(machineName=""), R.UNKNOWN_MACHINE),
    ("10,000-character name", machine(machineName="C" * 10_000), R.TOO_LONG),
    ("the other team's colour", machine(teamColor=1), R.WRONG_TEAM),
    ("another robot's number", machine(robotId=2), R.WRONG_ROBOT),
    ("a huge observation time", with_time(machine(), 2**62), R.OUT_OF_RANGE),
    ("a negative observation time", with_time(machine(), -5), R.OUT_OF_RANGE),
    ("light: NaN confidence", light(confidence=NAN), R.NOT_FINITE),
    ("light: unknown type", light(machineType="XX"), R.MALFORMED),
    ("light: internId 2^63", light(internId=2**63), R.OUT_OF_RANGE),
    ("light: other team", light(teamColor=1), R.WRONG_TEAM),
    (
        "zone: not empty",
        obs.ZoneObservation(teamColor=0, observationId=9, robotId=1, zone=4, empty=False),
        R.MALFORMED,
    ),
    (
        "zone: id 2^63",
        obs.ZoneObservation(teamColor=0, observationId=2**63, robotId=1, zone=4, empty=True),
        R.OUT_OF_RANGE,
    ),
    ("result: no executionResult", prs.PrsTask(teamColor=0, taskId=4, robotId=1), R.MALFORMED),
    ("result: long failureText", result(failureText="x" * 5000), R.TOO_LONG),
    ("result: other robot", result(robotId=3), R.WRONG_ROBOT),
    ("result: other team", result(teamColor=1), R.WRONG_TEAM),
    ("beacon: NaN pose", with_beacon(lambda b: setattr(b.pose, "x", NAN)), R.NOT_FINITE),
    (
        "beacon: long peer name",
        with_beacon(lambda b: setattr(b, "peer_name", "p" * 65)),
        R.TOO_LONG,
    ),
    ("beacon: seq 2^63", with_beacon(lambda b: setattr(b, "seq", 2**63)), R.OUT_OF_RANGE),
    ("beacon: other number", with_beacon(lambda b: setattr(b, "number", 2)), R.WRONG_ROBOT),
    ("capabilities: other team", prs.RobotCapabilities(teamColor=1, robotId=1), R.WRONG_TEAM),
]


@pytest.mark.parametrize(("what", "msg", "reason"), REFUSED, ids=[r[0] for r in REFUSED])
def test_a_bad_message_is_refused_with_its_reason(what: str, msg: Message, reason: int) -> None:
    with pytest.raises(Refused) as refused:
        check_message(msg, Team.CYAN, robot=1)
    assert refused.value.reason == reason, refused.value.text
    answer = refused.value.refusal()
    assert answer.reason == reason and len(answer.text) <= 200
    oid = getattr(msg, "observationId", None)
    if oid is not None:
        assert answer.observationId == oid
    elif isinstance(msg, prs.PrsTask):
        assert answer.resultTaskId == msg.taskId


GOOD: list[Message] = [
    machine(),
    machine(pose=None),
    machine(pose=(-6.5, -0.9, 3.0), machineZoneConfidence=0.0),  # the margin counts
    machine(observationId=MAX_ID, machineZoneConfidence=1.0),
    light(internId=MAX_ID),
    obs.ZoneObservation(teamColor=0, observationId=9, robotId=1, zone=24, empty=True),
    result(failureText="x" * 1000),
    beacon(1),
    prs.RobotCapabilities(teamColor=0, robotId=1, kinds=[prs.EXPLORE]),
]


@pytest.mark.parametrize("msg", GOOD, ids=[type(m).__name__ for m in GOOD])
def test_a_good_message_passes(msg: Message) -> None:
    check_message(msg, Team.CYAN, robot=1)


def test_a_refused_observation_is_answered_counted_and_never_reaches_the_belief() -> None:
    store = MemoryRecord()
    c = core(store)
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    c.tick(0.0)
    for i, bad in enumerate([machine(pose=(NAN, 1.0, 0.0)), machine(observationId=2**63)]):
        with pytest.raises(Refused):
            c.on_robot(1, bad, 0.1 * i)
    c.on_robot(1, machine(observationId=11), 0.2)
    store.commit()
    out = c.tick(1.5)
    [ack] = [m for r, m in out.to_robots if isinstance(m, obs.TeamLinkAck) and r == 1]
    assert list(ack.observationIds) == [11]
    assert [(x.observationId, x.reason) for x in ack.refused] == [
        (7, R.NOT_FINITE), (2**63, R.OUT_OF_RANGE),
    ]  # fmt: skip
    assert c.refused == {"NOT_FINITE": 1, "OUT_OF_RANGE": 1}
    assert [e.observation_id for e in store.of(ObservationAccepted)] == [11]
    [belief] = [m for m in out.to_all_robots if isinstance(m, obs.TeamFieldBelief)]
    poses = [(b.pose.x, b.pose.y, b.pose.ori) for b in belief.machines if b.HasField("pose")]
    assert poses and all(math.isfinite(v) for p in poses for v in p)


def test_a_row_the_store_refuses_is_answered_refused_also_when_sent_again() -> None:
    store = MemoryRecord()
    c = core(store)
    c.robot_connected(1, 0.0)
    c.on_robot(1, beacon(1), 0.0)
    c.on_robot(1, machine(observationId=5), 0.1)
    [_] = store.of(ObservationAccepted)
    store.refuse("IntegrityError: no")
    c.on_robot(1, machine(observationId=5), 0.2)  # the robot had sent it again meanwhile
    out = c.tick(0.3)
    [ack] = [m for r, m in out.to_robots if isinstance(m, obs.TeamLinkAck)]
    assert not ack.observationIds
    assert [(x.observationId, x.reason) for x in ack.refused] == [(5, R.STORE_REFUSED)] * 2


def _focus(oid: int) -> obs.MachineObservation:
    """A well-formed observation of robot 3 of the machine the hostile messages speak of."""
    return machine(
        observationId=oid, robotId=3, machineName=FOCUS_MACHINE, machineZone=FOCUS_ZONE,
        pose=(3.0, 5.2, 1.0),
    )  # fmt: skip


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.sampled_from([1, 2]).flatmap(lambda n: st.tuples(st.just(n), hostile(n))),
        max_size=30,
    )
)
def test_every_observation_and_result_is_answered_and_every_belief_is_finite(
    sent: list[tuple[int, Message]],
) -> None:
    """Whatever robots 1 and 2 send (robot 3 sends well-formed observations in between): each
    observation and result is answered on its link, acknowledged or refused (a robot that follows
    the doc never re-sends it forever), each refusal is counted, and no TeamFieldBelief carries a
    number that is not finite."""
    store = MemoryRecord()
    c = core(store)
    for robot in (1, 2, 3):
        c.robot_connected(robot, 0.0)
        c.on_robot(robot, beacon(robot), 0.0)
    asked: dict[int, set[tuple[str, int]]] = {1: set(), 2: set(), 3: set()}
    answered: dict[int, set[tuple[str, int]]] = {1: set(), 2: set(), 3: set()}
    beliefs: list[obs.TeamFieldBelief] = []
    raised = 0
    now = 0.0
    for i, (robot, msg) in enumerate([*sent, *[(3, _focus(100 + k)) for k in range(4)]]):
        now += 0.3
        if isinstance(msg, obs.MachineObservation | obs.LightObservation | obs.ZoneObservation):
            asked[robot].add(("observation", msg.observationId))
        elif isinstance(msg, prs.PrsTask):
            asked[robot].add(("result", msg.taskId))
        try:
            c.on_robot(robot, msg, now)
        except Refused:
            raised += 1
        except TeamLinkError:
            pass
        if i % 2 == 0:
            c.on_robot(3, _focus(i), now)
            asked[3].add(("observation", i))
        store.commit()
        out = c.tick(now)
        beliefs += [m for m in out.to_all_robots if isinstance(m, obs.TeamFieldBelief)]
        for to, m in out.to_robots:
            if isinstance(m, obs.TeamLinkAck):
                answered[to] |= {("observation", o) for o in m.observationIds}
                answered[to] |= {("result", t) for t in m.resultTaskIds}
                answered[to] |= {("observation", r.observationId) for r in m.refused}
                answered[to] |= {("result", r.resultTaskId) for r in m.refused}
    for robot in (1, 2, 3):
        assert asked[robot] <= answered[robot], robot
    assert sum(c.refused.values()) == raised
    assert beliefs and all(is_finite_belief(b) for b in beliefs)
    assert any(b.name == FOCUS_MACHINE and b.HasField("pose") for b in beliefs[-1].machines)
