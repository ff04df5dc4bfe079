"""Whatever the referee box and the robots send, the core only ever raises TeamLinkError (for a
robot's unusable message); the referee box's messages and the ticks never raise (h11's rule)."""

from __future__ import annotations

import contextlib

from google.protobuf.message import Message
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from field_model import Team
from teamserver.core import CoreSettings, TeamCore
from teamserver.team_link import TeamLinkError
from tests.support.wire_strategies import _message
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    ExplorationInfo_pb2,
    GameState_pb2,
    MachineInfo_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RingInfo_pb2,
    RobotInfo_pb2,
)
from wireformat.msgs.rcll_team import PrsTask_pb2, TeamObservations_pb2

ROBOT = [
    BeaconSignal_pb2.BeaconSignal,
    PrsTask_pb2.PrsTask,
    TeamObservations_pb2.MachineObservation,
    TeamObservations_pb2.LightObservation,
    TeamObservations_pb2.ZoneObservation,
    TeamObservations_pb2.TeamLinkAck,
]
REFBOX = [
    GameState_pb2.GameState,
    ExplorationInfo_pb2.ExplorationInfo,
    MachineInfo_pb2.MachineInfo,
    MachineReport_pb2.MachineReportInfo,
    OrderInfo_pb2.OrderInfo,
    RingInfo_pb2.RingInfo,
    RobotInfo_pb2.RobotInfo,
    BeaconSignal_pb2.BeaconSignal,
]

events = st.lists(
    st.one_of(
        st.tuples(st.just("robot"), st.integers(1, 3), st.sampled_from(ROBOT).flatmap(_message)),
        st.tuples(st.just("refbox"), st.just(0), st.sampled_from(REFBOX).flatmap(_message)),
        st.tuples(st.just("tick"), st.just(0), st.none()),
    ),
    max_size=40,
)


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(events, st.sampled_from(["exploration", "random"]))
def test_any_input_only_raises_the_peer_error(
    sequence: list[tuple[str, int, Message | None]], scheduler: str
) -> None:
    core = TeamCore(CoreSettings(Team.CYAN, "Carologistics", scheduler=scheduler, o_min=1))
    now = 0.0
    for robot in (1, 2, 3):
        core.robot_connected(robot, now)
    for kind, robot, message in sequence:
        now += 0.3
        if kind == "tick":
            core.tick(now)
        elif kind == "refbox":
            assert message is not None
            core.on_refbox(message, now)
        else:
            assert message is not None
            with contextlib.suppress(TeamLinkError):
                core.on_robot(robot, message, now)
    core.tick(now + 1.0)
