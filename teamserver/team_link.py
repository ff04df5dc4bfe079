"""Team-link messages <-> the teamserver's own terms (docs/team-link.md). No I/O.

Anything a robot sends is checked here: a message that does not make sense (unknown zone, a
result without executionResult) raises :class:`TeamLinkError`, which the robot server logs and
counts; it never reaches the decision logic.
"""

from __future__ import annotations

from google.protobuf.message import Message

from field_model import Team
from field_model.products import CapColor
from teamserver.knowledge import (
    EmptyZoneSighting,
    KnowledgeBase,
    LightSighting,
    MachineSighting,
    Sighting,
)
from teamserver.lights import LampPattern
from teamserver.tasks import FailureReason, MachinePoint, TaskKind, TaskResult, TaskSpec
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.timestamps import seconds, set_time

ZONES = range(1, 25)


class TeamLinkError(ValueError):
    """A robot sent something the teamserver cannot use."""


def zone_name(zone: int) -> str:
    return f"Z{zone}"


def parse_zone_name(text: str) -> int | None:
    if text.startswith("Z") and text[1:].isdigit() and int(text[1:]) in ZONES:
        return int(text[1:])
    return None


def task_message(team: Team, task_id: int, robot: int, spec: TaskSpec) -> prs.PrsTask:
    """The PrsTask that sends ``spec`` to ``robot``."""
    msg = prs.PrsTask(teamColor=int(team), taskId=task_id, robotId=robot)  # type: ignore[arg-type]
    kind = spec.kind
    if kind is TaskKind.EXPLORE:
        zone = "" if spec.zone is None else zone_name(spec.zone)
        msg.exploreTask.CopyFrom(
            prs.ExploreMachineTask(machine=spec.machine, side=spec.side, zoneId=zone)
        )
    elif kind is TaskKind.REPORT_ALL:
        msg.reportAllMachinesTask.report = True
    elif kind is TaskKind.GET_WORKPIECE:
        sub = msg.getWorkPieceTask
        sub.providing_station = spec.machine
        if spec.point is not None:
            sub.point = int(spec.point)  # type: ignore[assignment]
        if spec.color is not None:
            sub.base_color = spec.color  # type: ignore[assignment]
    elif kind is TaskKind.PREPARE_CAP:
        msg.prepareCapTask.cap_station = spec.machine
        msg.prepareCapTask.cap_color = "" if spec.color is None else CapColor(spec.color).name
    elif kind is TaskKind.DISPOSE:
        msg.disposeWorkPieceTask.station = spec.machine
        if spec.source:
            msg.disposeWorkPieceTask.feed_ring_station = spec.source
    elif kind is TaskKind.DELIVER:
        deliver = msg.deliverWorkPieceTask
        deliver.delivered_station = spec.machine
        if spec.point is not None:
            deliver.point = int(spec.point)  # type: ignore[assignment]
        if spec.gate is not None:
            deliver.gate = spec.gate
    elif kind is TaskKind.MOUNT_RING:
        msg.mountRingTask.ring_station = spec.machine
        msg.mountRingTask.ring_color = spec.color or 1  # type: ignore[assignment]
    elif kind is TaskKind.MOUNT_CAP:
        msg.mountCapTask.cap_station = spec.machine
        msg.mountCapTask.cap_color = spec.color or 1  # type: ignore[assignment]
    elif kind is TaskKind.FEED_SLIDE:
        feed = msg.feedSlideTask
        feed.ring_station = spec.machine
        if spec.source:
            feed.source_station = spec.source
        if spec.point is not None:
            feed.source_point = int(spec.point)  # type: ignore[assignment]
        if spec.color is not None:
            feed.base_color = spec.color  # type: ignore[assignment]
    else:
        move = msg.moveTask
        if spec.zone is not None:
            move.zone = spec.zone  # type: ignore[assignment]
        if spec.machine:
            move.waypoint = spec.machine
        if spec.x is not None and spec.y is not None:
            move.x, move.y = spec.x, spec.y
            move.ori = spec.ori or 0.0
    return msg


#: PrepareCapTask names the cap colour: "BLACK" or "GREY" (the CapColor names)
_CAP_COLORS = {c.name: int(c) for c in CapColor}


def spec_of(msg: prs.PrsTask) -> TaskSpec:
    """The sub-task of a PrsTask (for tools and robots written in Python)."""
    if msg.HasField("exploreTask"):
        t = msg.exploreTask
        return TaskSpec(
            TaskKind.EXPLORE, machine=t.machine, side=t.side, zone=parse_zone_name(t.zoneId)
        )
    if msg.HasField("reportAllMachinesTask"):
        return TaskSpec(TaskKind.REPORT_ALL)
    if msg.HasField("getWorkPieceTask"):
        g = msg.getWorkPieceTask
        color = g.base_color if g.HasField("base_color") else None
        return TaskSpec(
            TaskKind.GET_WORKPIECE,
            machine=g.providing_station,
            point=MachinePoint(g.point),
            color=color,
        )
    if msg.HasField("prepareCapTask"):
        p = msg.prepareCapTask
        return TaskSpec(
            TaskKind.PREPARE_CAP, machine=p.cap_station, color=_CAP_COLORS.get(p.cap_color)
        )
    if msg.HasField("disposeWorkPieceTask"):
        d = msg.disposeWorkPieceTask
        return TaskSpec(TaskKind.DISPOSE, machine=d.station, source=d.feed_ring_station)
    if msg.HasField("deliverWorkPieceTask"):
        v = msg.deliverWorkPieceTask
        gate = v.gate if v.HasField("gate") else None
        return TaskSpec(
            TaskKind.DELIVER, machine=v.delivered_station, point=MachinePoint(v.point), gate=gate
        )
    if msg.HasField("mountRingTask"):
        r = msg.mountRingTask
        return TaskSpec(TaskKind.MOUNT_RING, machine=r.ring_station, color=r.ring_color)
    if msg.HasField("mountCapTask"):
        c = msg.mountCapTask
        return TaskSpec(TaskKind.MOUNT_CAP, machine=c.cap_station, color=c.cap_color)
    if msg.HasField("feedSlideTask"):
        f = msg.feedSlideTask
        color = f.base_color if f.HasField("base_color") else None
        point = MachinePoint(f.source_point) if f.HasField("source_station") else None
        return TaskSpec(
            TaskKind.FEED_SLIDE,
            machine=f.ring_station,
            source=f.source_station,
            point=point,
            color=color,
        )
    if msg.HasField("moveTask"):
        m = msg.moveTask
        return TaskSpec(
            TaskKind.MOVE,
            zone=m.zone if m.HasField("zone") else None,
            machine=m.waypoint,
            x=m.x if m.HasField("x") else None,
            y=m.y if m.HasField("y") else None,
            ori=m.ori if m.HasField("ori") else None,
        )
    raise TeamLinkError(f"task {msg.taskId} carries no sub-task")


def cancel_message(team: Team, task_id: int, robot: int) -> prs.PrsTask:
    return prs.PrsTask(teamColor=int(team), taskId=task_id, robotId=robot, cancel=True)  # type: ignore[arg-type]


def result_of(msg: prs.PrsTask) -> TaskResult:
    """A robot's result (a PrsTask with executionResult)."""
    if not msg.HasField("executionResult"):
        raise TeamLinkError(f"task {msg.taskId}: a PrsTask from a robot needs executionResult")
    reason = (
        FailureReason(msg.failureReason)
        if msg.HasField("failureReason")
        else FailureReason.FAILURE_UNSPECIFIED
    )
    return TaskResult(
        task_id=msg.taskId,
        robot=msg.robotId,
        success=msg.executionResult == prs.PrsTask.SUCCESS,
        reason=reason,
        text=msg.failureText,
        holding=msg.holding if msg.HasField("holding") else None,
    )


def _check_zone(zone: int) -> int:
    if zone not in ZONES:
        raise TeamLinkError(f"no zone {zone}")
    return zone


def sighting_of(msg: Message) -> tuple[int, int, Sighting]:
    """(robot, observation id, sighting) of an observation message."""
    if isinstance(msg, obs.MachineObservation):
        t = seconds(msg.observationTimeGame) if msg.HasField("observationTimeGame") else 0.0
        pose = (msg.pose.x, msg.pose.y, msg.pose.ori) if msg.HasField("pose") else None
        s: Sighting = MachineSighting(
            msg.robotId, _check_zone(msg.machineZone), msg.machineName, msg.machineZoneConfidence,
            t, pose,
        )  # fmt: skip
    elif isinstance(msg, obs.LightObservation):
        t = seconds(msg.observationTimeGame) if msg.HasField("observationTimeGame") else 0.0
        pattern = LampPattern.of(msg.red, msg.yellow, msg.green)
        s = LightSighting(
            msg.robotId, _check_zone(msg.machineZone), msg.machineName, pattern, msg.confidence, t
        )
    elif isinstance(msg, obs.ZoneObservation):
        if not msg.empty:
            raise TeamLinkError("a ZoneObservation with empty = false carries nothing to count")
        t = seconds(msg.observationTimeGame) if msg.HasField("observationTimeGame") else 0.0
        s = EmptyZoneSighting(msg.robotId, _check_zone(msg.zone), t)
    else:
        raise TeamLinkError(f"{msg.DESCRIPTOR.full_name} is no observation")
    return msg.robotId, msg.observationId, s


def ack_message(
    robot: int,
    observation_ids: list[int],
    task_ids: list[int],
    refused: list[obs.Refusal] | None = None,
) -> obs.TeamLinkAck:
    return obs.TeamLinkAck(
        robotId=robot, observationIds=observation_ids, resultTaskIds=task_ids, refused=refused
    )


#: rcll_team.TaskKind -> TaskKind
WIRE_KINDS: dict[int, TaskKind] = {
    prs.EXPLORE: TaskKind.EXPLORE,
    prs.REPORT_ALL: TaskKind.REPORT_ALL,
    prs.GET_WORKPIECE: TaskKind.GET_WORKPIECE,
    prs.PREPARE_CAP: TaskKind.PREPARE_CAP,
    prs.DISPOSE: TaskKind.DISPOSE,
    prs.DELIVER: TaskKind.DELIVER,
    prs.MOUNT_RING: TaskKind.MOUNT_RING,
    prs.MOUNT_CAP: TaskKind.MOUNT_CAP,
    prs.FEED_SLIDE: TaskKind.FEED_SLIDE,
    prs.MOVE: TaskKind.MOVE,
}


def kinds_of(msg: prs.RobotCapabilities) -> frozenset[TaskKind]:
    """The task kinds a RobotCapabilities announces (values this side does not know are
    left out)."""
    return frozenset(WIRE_KINDS[k] for k in msg.kinds if k in WIRE_KINDS)


def capabilities_message(team: Team, robot: int, kinds: list[TaskKind]) -> prs.RobotCapabilities:
    """A robot's RobotCapabilities (for tools and robots written in Python)."""
    wire = {v: k for k, v in WIRE_KINDS.items()}
    msg = prs.RobotCapabilities(teamColor=int(team), robotId=robot)  # type: ignore[arg-type]
    msg.kinds.extend(wire[k] for k in kinds)  # type: ignore[misc]
    return msg


def server_beacon(
    team: Team, team_name: str, seq: int, game_time: float
) -> BeaconSignal_pb2.BeaconSignal:
    """The teamserver's own beacon on a robot link (number 0)."""
    b = BeaconSignal_pb2.BeaconSignal(
        seq=seq,
        team_name=team_name,
        peer_name="teamserver",
        number=0,
        team_color=int(team),  # type: ignore[arg-type]
    )
    set_time(b.time, game_time)
    return b


def field_belief_message(kb: KnowledgeBase, game_time: float) -> obs.TeamFieldBelief:
    """The team's conflict-free field for the robots (TeamFieldBelief)."""
    msg = obs.TeamFieldBelief()
    for name, placed in sorted(kb.conflict_free().items()):
        entry = msg.machines.add(name=name, zone=placed.zone)
        entry.probability = kb.share(name, placed.zone)
        if placed.certain:
            entry.certain = True
        pose = kb.pose_of(name)
        if pose is not None:
            entry.pose.x, entry.pose.y, entry.pose.ori = pose
            set_time(entry.pose.timestamp, game_time)
    return msg
