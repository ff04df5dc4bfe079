"""The team link: Listing 6.28's field numbers, registry keys, and the conversions both ways."""

from __future__ import annotations

import pytest

from field_model import Team
from teamserver.knowledge import EmptyZoneSighting, LightSighting, MachineSighting
from teamserver.lights import LampPattern, LampState
from teamserver.tasks import FailureReason, MachinePoint, TaskKind, TaskSpec
from teamserver.team_link import (
    TeamLinkError,
    cancel_message,
    result_of,
    sighting_of,
    spec_of,
    task_message,
)
from wireformat.codec import MessageCodec
from wireformat.frame import StreamDecoder
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.registry import default_registry

LISTING_6_28 = {
    "teamColor": 1,
    "taskId": 2,
    "robotId": 3,
    "executionResult": 4,
    "reportAllMachinesTask": 5,
    "exploreTask": 6,
    "getWorkPieceTask": 7,
    "prepareCapTask": 8,
    "disposeWorkPieceTask": 9,
    "deliverWorkPieceTask": 10,
}


def test_prs_task_has_the_thesis_numbers_and_only_optional_extensions() -> None:
    fields = {f.name: f for f in prs.PrsTask.DESCRIPTOR.fields}
    assert {name: fields[name].number for name in LISTING_6_28} == LISTING_6_28
    required = {name for name, f in fields.items() if f.is_required}
    assert required == {"teamColor", "taskId", "robotId"}
    assert all(f.number > 10 for name, f in fields.items() if name not in LISTING_6_28)
    assert prs.PrsTask.SUCCESS == 1 and prs.PrsTask.FAIL == 2
    explore = {f.name: f.number for f in prs.ExploreMachineTask.DESCRIPTOR.fields}
    assert explore == {"machine": 1, "side": 2, "zoneId": 3}


def test_every_team_link_message_is_registered_under_comp_id_5006() -> None:
    registry = default_registry()
    for cls, msg_type in [
        (prs.PrsTask, 701),
        (obs.MachineObservation, 702),
        (obs.LightObservation, 703),
        (obs.ZoneObservation, 704),
        (obs.TeamLinkAck, 705),
    ]:
        assert registry.message_class((5006, msg_type)) is cls


SPECS = [
    TaskSpec(TaskKind.EXPLORE, machine="C-CS1", zone=10),
    TaskSpec(TaskKind.EXPLORE, zone=3),
    TaskSpec(TaskKind.REPORT_ALL),
    TaskSpec(TaskKind.GET_WORKPIECE, machine="C-BS", point=MachinePoint.OUTPUT, color=2),
    TaskSpec(TaskKind.PREPARE_CAP, machine="C-CS2", color=1),
    TaskSpec(TaskKind.DISPOSE, machine="C-CS2"),
    TaskSpec(TaskKind.DISPOSE, machine="C-CS2", source="C-RS1"),
    TaskSpec(TaskKind.DELIVER, machine="C-DS", point=MachinePoint.INPUT, gate=2),
    TaskSpec(TaskKind.MOUNT_RING, machine="C-RS1", color=3),
    TaskSpec(TaskKind.MOUNT_CAP, machine="C-CS1", color=2),
    TaskSpec(
        TaskKind.FEED_SLIDE, machine="C-RS2", source="C-BS", point=MachinePoint.OUTPUT, color=1
    ),
    TaskSpec(TaskKind.FEED_SLIDE, machine="C-RS2"),
    TaskSpec(TaskKind.MOVE, zone=7),
    TaskSpec(TaskKind.MOVE, x=1.5, y=2.0, ori=0.5),
]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.describe())
def test_a_task_survives_the_wire(spec: TaskSpec) -> None:
    codec = MessageCodec()
    msg = task_message(Team.MAGENTA, 42, 3, spec)
    [frame] = StreamDecoder().feed(codec.encode(msg))
    back = codec.parse(frame)
    assert isinstance(back, prs.PrsTask)
    assert (back.teamColor, back.taskId, back.robotId) == (1, 42, 3)
    assert spec_of(back) == spec


def test_results_cancels_and_bad_input() -> None:
    result = prs.PrsTask(
        teamColor=0, taskId=7, robotId=2, executionResult=prs.PrsTask.FAIL,
        failureReason=prs.MACHINE_NOT_FOUND, failureText="zone empty", holding=False,
    )  # fmt: skip
    r = result_of(result)
    assert (r.task_id, r.robot, r.success, r.reason, r.holding) == (
        7, 2, False, FailureReason.MACHINE_NOT_FOUND, False,
    )  # fmt: skip
    assert cancel_message(Team.CYAN, 7, 2).cancel
    with pytest.raises(TeamLinkError):
        result_of(prs.PrsTask(teamColor=0, taskId=7, robotId=2))
    with pytest.raises(TeamLinkError):
        spec_of(prs.PrsTask(teamColor=0, taskId=7, robotId=2))


def test_observations_become_sightings() -> None:
    m = obs.MachineObservation(
        teamColor=0, observationId=5, robotId=1, machineName="C-RS1", machineZone=3,
        machineZoneConfidence=0.8,
    )  # fmt: skip
    m.observationTimeGame.sec, m.observationTimeGame.nsec = 12, 500_000_000
    assert sighting_of(m) == (1, 5, MachineSighting(1, 3, "C-RS1", 0.8, 12.5))
    light = obs.LightObservation(
        teamColor=0, observationId=6, robotId=1, machineName="C-RS1", machineZone=3,
        red=0, yellow=1, green=2, confidence=0.9,
    )  # fmt: skip
    on, off, blink = LampState.ON, LampState.OFF, LampState.BLINK
    assert sighting_of(light)[2] == LightSighting(1, 3, "C-RS1", LampPattern(off, on, blink), 0.9)
    empty = obs.ZoneObservation(teamColor=0, observationId=7, robotId=2, zone=4, empty=True)
    assert sighting_of(empty)[2] == EmptyZoneSighting(2, 4)
    with pytest.raises(TeamLinkError):
        sighting_of(
            obs.ZoneObservation(teamColor=0, observationId=7, robotId=2, zone=4, empty=False)
        )


def test_the_field_belief_lists_both_teams_machines_with_zone_pose_and_probability() -> None:
    from teamserver.knowledge import KnowledgeBase
    from teamserver.team_link import field_belief_message

    kb = KnowledgeBase(Team.CYAN)
    for _ in range(3):
        kb.add(MachineSighting(1, 3, "C-RS1", 0.9, pose=(1.0, 3.5, 0.0)))
    kb.set_certain("C-BS", 9)
    msg = field_belief_message(kb, 12.0)
    rows = {m.name: m for m in msg.machines}
    assert set(rows) == {"C-RS1", "M-RS1", "C-BS", "M-BS"}
    assert rows["C-RS1"].zone == 3 and rows["C-RS1"].probability > 0.9
    assert rows["C-RS1"].pose.x == 1.0 and rows["M-RS1"].pose.x == -1.0
    assert (
        rows["C-BS"].certain
        and rows["C-BS"].probability == 1.0
        and not rows["C-BS"].HasField("pose")
    )
    assert default_registry().message_class((5006, 706)) is obs.TeamFieldBelief
