"""Hypothesis strategies for what a robot may send over the team link: mostly well-formed
messages with, field by field, now and then a hostile value (NaN and infinite numbers, poses off
the field, ids beyond 2^63, unknown, empty and endless names, the other team's colour, other
robots' numbers, results for tasks that do not exist), and now and then any registered message.
Every message is complete (it encodes), so it can go over a real link."""

from __future__ import annotations

import math
from typing import Any, TypeVar

from google.protobuf.message import Message
from hypothesis import strategies as st

from field_model import MACHINE_NAMES
from tests.support.wire_strategies import any_message
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs

T = TypeVar("T")


def mostly(good: st.SearchStrategy[T], bad: st.SearchStrategy[T]) -> st.SearchStrategy[T]:
    """``good`` three times in four, else ``bad``: most messages get past most checks."""
    return st.integers(0, 3).flatmap(lambda i: bad if i == 0 else good)


BAD_NUMBERS = st.one_of(
    st.floats(), st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e9, 7.6, -0.0])
)
xs = mostly(st.floats(-6.0, 6.0), BAD_NUMBERS)  # the field, -6..6 x 0..6 m
ys = mostly(st.floats(-1.0, 6.0), BAD_NUMBERS)  # with the insertion areas
headings = mostly(st.floats(-math.pi, math.pi), BAD_NUMBERS)
confidences = mostly(st.floats(0.0, 1.0), BAD_NUMBERS)
ids = mostly(
    st.integers(0, 2**63 - 1),
    st.one_of(st.integers(2**63, 2**64 - 1), st.sampled_from([2**63, 2**64 - 1])),
)
#: most messages speak of the machine and zone the well-formed robots see, so that a bad number
#: that got in would reach that machine's belief
FOCUS_MACHINE, FOCUS_ZONE = "C-RS1", 5
names = mostly(
    mostly(st.just(FOCUS_MACHINE), st.sampled_from(MACHINE_NAMES)),
    st.one_of(st.text(max_size=80), st.just("C" * 10_000), st.just(""), st.just("C-XX9")),
)
colors = mostly(st.just(0), st.just(1))
zones = mostly(st.just(FOCUS_ZONE), st.integers(1, 24))  # a closed enum: no other value encodes
seconds = mostly(st.integers(0, 1200), st.integers(-(2**63), 2**63 - 1))
machine_types = mostly(st.sampled_from(["", "BS", "CS", "DS", "RS"]), st.sampled_from(["XX"]))


def robot_ids(number: int) -> st.SearchStrategy[int]:
    return mostly(st.just(number), st.sampled_from([0, 1, 2, 3, 7, 2**32 - 1]))


@st.composite
def _pose(draw: st.DrawFn, msg: Any) -> None:
    msg.x, msg.y, msg.ori = draw(xs), draw(ys), draw(headings)
    msg.timestamp.sec, msg.timestamp.nsec = draw(seconds), 0  # required


@st.composite
def machine_observation(draw: st.DrawFn, number: int) -> Message:
    m = obs.MachineObservation(
        teamColor=draw(colors), observationId=draw(ids), robotId=draw(robot_ids(number)),
        machineName=draw(names), machineZone=draw(zones), machineZoneConfidence=draw(confidences),
    )  # fmt: skip
    if draw(st.booleans()):
        draw(_pose(m.pose))
    if draw(st.booleans()):
        m.observationTimeGame.sec, m.observationTimeGame.nsec = draw(seconds), 0
    return m


@st.composite
def light_observation(draw: st.DrawFn, number: int) -> Message:
    m = obs.LightObservation(
        teamColor=draw(colors), observationId=draw(ids), robotId=draw(robot_ids(number)),
        machineName=draw(names), machineZone=draw(zones), red=draw(st.integers(0, 2)),
        yellow=draw(st.integers(0, 2)), green=draw(st.integers(0, 2)),
        confidence=draw(confidences), machineType=draw(machine_types),
    )  # fmt: skip
    if draw(st.booleans()):
        m.internId = draw(ids)
    if draw(st.booleans()):
        draw(_pose(m.pose))
    return m


@st.composite
def zone_observation(draw: st.DrawFn, number: int) -> Message:
    return obs.ZoneObservation(
        teamColor=draw(colors), observationId=draw(ids), robotId=draw(robot_ids(number)),
        zone=draw(zones), empty=draw(mostly(st.just(True), st.just(False))),
    )  # fmt: skip


@st.composite
def result(draw: st.DrawFn, number: int) -> Message:
    m = prs.PrsTask(teamColor=draw(colors), taskId=draw(st.integers(0, 2**32 - 1)))
    m.robotId = draw(robot_ids(number))
    if draw(mostly(st.just(True), st.just(False))):
        m.executionResult = draw(st.sampled_from([prs.PrsTask.SUCCESS, prs.PrsTask.FAIL]))
    m.failureText = draw(mostly(st.text(max_size=40), st.just("x" * 5000)))
    return m


@st.composite
def beacon(draw: st.DrawFn, number: int) -> Message:
    b = BeaconSignal_pb2.BeaconSignal(
        seq=draw(ids), number=draw(robot_ids(number)),
        team_name=draw(mostly(st.just("Carologistics"), st.text(max_size=100))),
        peer_name=draw(mostly(st.just(f"R-{number}"), st.text(max_size=100))),
        team_color=draw(colors),
    )  # fmt: skip
    b.time.sec, b.time.nsec = draw(seconds), 0
    if draw(st.booleans()):
        draw(_pose(b.pose))
    return b


def capabilities(number: int) -> st.SearchStrategy[Message]:
    return st.builds(
        lambda c, r, k: prs.RobotCapabilities(teamColor=c, robotId=r, kinds=k),
        colors, robot_ids(number),
        st.lists(st.sampled_from(list(prs.TaskKind.values())), max_size=25),
    )  # fmt: skip


def hostile(number: int) -> st.SearchStrategy[Message]:
    """One message robot ``number`` might send on its link, well-formed or not."""
    return st.one_of(
        machine_observation(number), light_observation(number), zone_observation(number),
        result(number), beacon(number), capabilities(number), any_message(),
    )  # fmt: skip


def is_finite_belief(belief: obs.TeamFieldBelief) -> bool:
    """Every number of a TeamFieldBelief finite, every probability in [0, 1]."""
    for b in belief.machines:
        if not (math.isfinite(b.probability) and 0.0 <= b.probability <= 1.0):
            return False
        if not all(math.isfinite(v) for v in (b.pose.x, b.pose.y, b.pose.ori)):
            return False
    return True
