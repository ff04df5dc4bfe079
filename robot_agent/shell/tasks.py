"""Team-link tasks (``rcll_team.PrsTask``, docs/team-link.md) <-> ``RobotTask`` and results. No I/O.

A PrsTask carries exactly one sub-task; :func:`robot_task_of` maps it onto the plan library's
``RobotTask`` and raises ``TaskError`` for anything the agent cannot run (the robot answers FAIL
REJECTED with the error as failureText): more than one sub-task, an unknown machine, zone or
way-point, a point that is not finite or off the field. :func:`failure_reason_of` turns a
failed intention's reason and the skill that failed last into the team link's
``FailureReason``.
"""

from __future__ import annotations

import enum
import math

from field_model import MACHINE_NAMES, Side, Team, in_field
from field_model.products import BaseColor, CapColor, RingColor
from robot_agent.plans import RobotTask, TaskError, TaskKind
from robot_agent.vocabulary import (
    ALIGN,
    CLASSIFY_LIGHT,
    GRIPPER,
    LOOK_AROUND,
    MOVE_TO_WAYPOINT,
    PREPARE_MACHINE,
    parse_machine_waypoint,
    parse_zone_waypoint,
    zone_waypoint,
)
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.prs_task import FailureReason as FailureReason  # the agent's reasons

#: the way-point a MoveTask to a point defines: ``task-<id>``
POINT_WAYPOINT = "task-{task_id}"
#: metres around the field where a MoveTask's point may lie (the insertion areas are 1 m deep)
POINT_MARGIN = 1.0
#: the sub-task fields of PrsTask
SUB_TASKS = (
    "exploreTask", "reportAllMachinesTask", "getWorkPieceTask", "prepareCapTask",
    "disposeWorkPieceTask", "deliverWorkPieceTask", "mountRingTask", "mountCapTask",
    "feedSlideTask", "moveTask",
)  # fmt: skip
#: the sub-task kinds this agent runs (its RobotCapabilities; not reportAllMachinesTask)
CAPABILITIES = (
    prs.EXPLORE, prs.GET_WORKPIECE, prs.PREPARE_CAP, prs.DISPOSE, prs.DELIVER, prs.MOUNT_RING,
    prs.MOUNT_CAP, prs.FEED_SLIDE, prs.MOVE,
)  # fmt: skip


def capabilities_message(team: Team, robot: int) -> prs.RobotCapabilities:
    """What this agent runs, for the teamserver (docs/team-link.md, "Capabilities")."""
    return prs.RobotCapabilities(teamColor=int(team), robotId=robot, kinds=CAPABILITIES)  # type: ignore[arg-type]


def task_content(msg: prs.PrsTask) -> bytes:
    """What a task asks, to tell a re-send from a reused id: the message without cancel."""
    copy = prs.PrsTask()
    copy.CopyFrom(msg)
    copy.ClearField("cancel")
    return copy.SerializePartialToString(deterministic=True)  # never raises


_SIDES = {"": None, "input": Side.INPUT, "output": Side.OUTPUT}
_CAPS = {"": None, "BLACK": CapColor.BLACK, "GREY": CapColor.GREY}


def _zone(text: str, task_id: int) -> int | None:
    if not text:
        return None
    zone = parse_zone_waypoint(text)
    if zone is None:
        raise TaskError(f"task {task_id}: no zone {text[:64]!r}")
    return zone


def _waypoint(name: str, team: Team, task_id: int) -> str:
    """A way-point name this agent knows: a zone, a machine's side, a start spot."""
    parsed = parse_machine_waypoint(name)
    machine = parsed is not None and parsed[0] in MACHINE_NAMES
    starts = {f"{team.prefix}-START{i}" for i in (1, 2, 3)}
    if parse_zone_waypoint(name) is None and name not in starts and not machine:
        raise TaskError(f"task {task_id}: unknown way-point {name[:64]!r}")
    return name


def _point(m: prs.MoveTask, task_id: int) -> tuple[float, float, float]:
    point = (float(m.x), float(m.y), float(m.ori))
    if not all(math.isfinite(v) for v in point):
        raise TaskError(f"task {task_id}: the point {point} is not finite")
    if not in_field(point[0], point[1], POINT_MARGIN):
        raise TaskError(f"task {task_id}: the point ({point[0]}, {point[1]}) is off the field")
    return point


def _machine(name: str, task_id: int) -> str | None:
    if not name:
        return None
    if name not in MACHINE_NAMES:
        raise TaskError(f"task {task_id}: unknown machine {name[:64]!r}")
    return name


def _enum(kind: type[enum.IntEnum], value: int, task_id: int) -> enum.IntEnum:
    try:
        return kind(value)
    except ValueError:
        raise TaskError(f"task {task_id}: no {kind.__name__} {value}") from None


def robot_task_of(
    msg: prs.PrsTask, team: Team
) -> tuple[RobotTask, tuple[float, float, float] | None]:
    """The task of a PrsTask, and the point of a MoveTask to a point (defined by the caller as
    the way-point ``task.waypoint``). Raises ``TaskError`` when the agent cannot run it."""
    tid = msg.taskId
    if msg.teamColor != int(team):
        raise TaskError(f"task {tid}: for the other team")
    carried = [name for name in SUB_TASKS if msg.HasField(name)]  # type: ignore[arg-type]
    if len(carried) > 1:
        raise TaskError(f"task {tid} carries {len(carried)} sub-tasks ({', '.join(carried)})")
    if msg.HasField("exploreTask"):
        e = msg.exploreTask
        if e.side not in _SIDES:
            raise TaskError(f"task {tid}: no side {e.side!r}")
        task = RobotTask(
            tid, TaskKind.EXPLORE_MACHINE, machine=_machine(e.machine, tid),
            side=_SIDES[e.side], zone=_zone(e.zoneId, tid),
        )  # fmt: skip
        return task, None
    if msg.HasField("getWorkPieceTask"):
        g = msg.getWorkPieceTask
        if g.point != prs.OUTPUT:
            raise TaskError(f"task {tid}: taking a workpiece only from an output")
        base = _enum(BaseColor, g.base_color, tid) if g.HasField("base_color") else None
        machine = _machine(g.providing_station, tid)
        return RobotTask(tid, TaskKind.GET_WORKPIECE, machine=machine, base_color=base), None  # type: ignore[arg-type]
    if msg.HasField("prepareCapTask"):
        p = msg.prepareCapTask
        if p.cap_color not in _CAPS:
            raise TaskError(f"task {tid}: no cap colour {p.cap_color!r}")
        machine = _machine(p.cap_station, tid)
        return RobotTask(
            tid, TaskKind.PREPARE_CAP, machine=machine, cap_color=_CAPS[p.cap_color]
        ), None
    if msg.HasField("disposeWorkPieceTask"):
        d = msg.disposeWorkPieceTask
        task = RobotTask(
            tid, TaskKind.DISPOSE_WORKPIECE, machine=_machine(d.station, tid),
            ring_station=_machine(d.feed_ring_station, tid),
        )  # fmt: skip
        return task, None
    if msg.HasField("deliverWorkPieceTask"):
        v = msg.deliverWorkPieceTask
        if v.point != prs.INPUT:
            raise TaskError(f"task {tid}: delivering only to an input")
        gate = v.gate if v.HasField("gate") and v.gate else None
        machine = _machine(v.delivered_station, tid)
        return RobotTask(tid, TaskKind.DELIVER_WORKPIECE, machine=machine, gate=gate), None
    if msg.HasField("mountRingTask"):
        r = msg.mountRingTask
        ring = _enum(RingColor, r.ring_color, tid)
        machine = _machine(r.ring_station, tid)
        return RobotTask(tid, TaskKind.MOUNT_RING, machine=machine, ring_color=ring), None  # type: ignore[arg-type]
    if msg.HasField("mountCapTask"):
        c = msg.mountCapTask
        cap = _enum(CapColor, c.cap_color, tid)
        machine = _machine(c.cap_station, tid)
        return RobotTask(tid, TaskKind.MOUNT_CAP, machine=machine, cap_color=cap), None  # type: ignore[arg-type]
    if msg.HasField("feedSlideTask"):
        f = msg.feedSlideTask
        rs = _machine(f.ring_station, tid)
        if f.source_station and f.source_station != f"{f.ring_station[:2]}BS":
            raise TaskError(f"task {tid}: bases for a slide come from the team's base station")
        if f.HasField("source_station") and f.source_point != prs.OUTPUT:
            raise TaskError(f"task {tid}: bases for a slide come from an output")
        base = _enum(BaseColor, f.base_color, tid) if f.HasField("base_color") else None
        return RobotTask(tid, TaskKind.FEED_SLIDE, machine=rs, base_color=base), None  # type: ignore[arg-type]
    if msg.HasField("moveTask"):
        m = msg.moveTask
        if m.HasField("x") and m.HasField("y"):
            point = _point(m, tid)
            name = POINT_WAYPOINT.format(task_id=tid)
            return RobotTask(tid, TaskKind.MOVE, waypoint=name), point
        if m.waypoint:
            return RobotTask(tid, TaskKind.MOVE, waypoint=_waypoint(m.waypoint, team, tid)), None
        if m.HasField("zone"):
            waypoint = zone_waypoint(_zone(f"Z{m.zone}", tid) or 0)
            return RobotTask(tid, TaskKind.MOVE, waypoint=waypoint), None
        raise TaskError(f"task {tid}: a move needs a point, a way-point or a zone")
    if msg.HasField("reportAllMachinesTask"):
        raise TaskError(f"task {tid}: this agent does not report machines (the teamserver does)")
    raise TaskError(f"task {tid} carries no sub-task")


#: the skill that failed last -> the reason of the task's failure
_SKILL_REASONS = {
    MOVE_TO_WAYPOINT: FailureReason.NAVIGATION_FAILED,
    LOOK_AROUND: FailureReason.NAVIGATION_FAILED,
    ALIGN: FailureReason.ALIGNMENT_FAILED,
    GRIPPER: FailureReason.GRIPPER_FAILED,
    CLASSIFY_LIGHT: FailureReason.LIGHT_NOT_DETECTED,
    PREPARE_MACHINE: FailureReason.MACHINE_NOT_READY,
}


def failure_reason_of(reason: str, last_failed_skill: str | None) -> FailureReason:
    """The team link's reason for a task that failed with ``reason`` (the plan's text)."""
    text = reason.lower()
    if text.startswith("no machine found in"):
        return FailureReason.MACHINE_NOT_FOUND
    if "not holding" in text or "nothing_there" in text:
        return FailureReason.NO_WORKPIECE
    if text.startswith("already holding"):
        return FailureReason.REJECTED
    if "could not reach" in text or "way-point of" in text:
        return FailureReason.NAVIGATION_FAILED
    if "the machine in front is not" in text:
        return FailureReason.ALIGNMENT_FAILED
    if "waiting for" in text and "machine_state" in text and last_failed_skill is None:
        return FailureReason.MACHINE_NOT_READY  # the wait for the machine's state ran out
    if last_failed_skill is not None and last_failed_skill in _SKILL_REASONS:
        return _SKILL_REASONS[last_failed_skill]
    if "timed out" in text:
        return FailureReason.TIMEOUT
    return FailureReason.FAILURE_UNSPECIFIED


def result_message(
    team: Team,
    task_id: int,
    robot: int,
    success: bool,
    holding: bool,
    reason: FailureReason = FailureReason.FAILURE_UNSPECIFIED,
    text: str = "",
) -> prs.PrsTask:
    """A task's result as the teamserver takes it."""
    msg = prs.PrsTask(teamColor=int(team), taskId=task_id, robotId=robot, holding=holding)  # type: ignore[arg-type]
    msg.executionResult = prs.PrsTask.SUCCESS if success else prs.PrsTask.FAIL
    if not success:
        msg.failureReason = int(reason)  # type: ignore[assignment]
        if text:
            msg.failureText = text[:500]
    return msg
