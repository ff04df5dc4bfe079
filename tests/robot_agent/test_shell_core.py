"""The agent's I/O-free shell core: PrsTask mapping, failure reasons, pending reports, the task
lifecycle (busy, duplicate, cancel, rejected) without sockets."""

from __future__ import annotations

import math

import pytest

from field_model import Side, Team
from field_model.products import BaseColor, CapColor, RingColor
from robot_agent.executive import SkillStatus
from robot_agent.plans import RobotTask, TaskError, TaskKind
from robot_agent.shell.core import AgentCore, Identity, zone_confidence
from robot_agent.shell.link_skills import PreparedCheck
from robot_agent.shell.pending_reports import LightReading, PendingReports
from robot_agent.shell.tasks import FailureReason, failure_reason_of, robot_task_of
from robot_agent.task_sender import TaskOptions, build_task
from wireformat.msgs.llsf_msgs import MachineInfo_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs

CYAN = Team.CYAN
MOVE, LIGHT, PREPARE = "move_to_waypoint", "classify_light", "prepare_machine"


def _task(**options: object) -> prs.PrsTask:
    return build_task(CYAN, 5, 1, TaskOptions(**options))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("options", "expected"),
    [
        (
            {"kind": "explore", "zone": 10, "machine": "C-CS1", "side": "output"},
            RobotTask(5, TaskKind.EXPLORE_MACHINE, machine="C-CS1", side=Side.OUTPUT, zone=10),
        ),
        ({"kind": "explore", "zone": 4}, RobotTask(5, TaskKind.EXPLORE_MACHINE, zone=4)),
        ({"kind": "move", "zone": 7}, RobotTask(5, TaskKind.MOVE, waypoint="Z7")),
        (
            {"kind": "move", "waypoint": "C-START2"},
            RobotTask(5, TaskKind.MOVE, waypoint="C-START2"),
        ),
        (
            {"kind": "get-workpiece", "machine": "C-BS", "base_color": "black"},
            RobotTask(5, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.BLACK),
        ),
        (
            {"kind": "prepare-cap", "machine": "C-CS2", "cap_color": "black"},
            RobotTask(5, TaskKind.PREPARE_CAP, machine="C-CS2", cap_color=CapColor.BLACK),
        ),
        (
            {"kind": "mount-ring", "machine": "C-RS2", "ring_color": "orange"},
            RobotTask(5, TaskKind.MOUNT_RING, machine="C-RS2", ring_color=RingColor.ORANGE),
        ),
        (
            {"kind": "mount-cap", "machine": "C-CS1", "cap_color": "grey"},
            RobotTask(5, TaskKind.MOUNT_CAP, machine="C-CS1", cap_color=CapColor.GREY),
        ),
        (
            {"kind": "feed-slide", "machine": "C-RS1", "base_color": "red"},
            RobotTask(5, TaskKind.FEED_SLIDE, machine="C-RS1", base_color=BaseColor.RED),
        ),
        (
            {"kind": "dispose", "machine": "C-CS1", "ring_station": "C-RS2"},
            RobotTask(5, TaskKind.DISPOSE_WORKPIECE, machine="C-CS1", ring_station="C-RS2"),
        ),
        (
            {"kind": "deliver", "machine": "C-DS", "gate": 2},
            RobotTask(5, TaskKind.DELIVER_WORKPIECE, machine="C-DS", gate=2),
        ),
    ],
)
def test_every_sub_task_maps_onto_a_robot_task(
    options: dict[str, object], expected: RobotTask
) -> None:
    task, point = robot_task_of(_task(**options), CYAN)
    assert task == expected
    assert point is None


def test_a_move_to_a_point_defines_its_own_way_point() -> None:
    task, point = robot_task_of(_task(kind="move", point=(1.0, 2.0, 0.5)), CYAN)
    assert task.waypoint == "task-5"
    assert point == pytest.approx((1.0, 2.0, 0.5))


@pytest.mark.parametrize(
    ("message", "why"),
    [
        (prs.PrsTask(teamColor=0, taskId=5, robotId=1), "no sub-task"),  # type: ignore[arg-type]
        (_task(kind="explore", zone=3), None),
    ],
)
def test_tasks_the_agent_cannot_run_raise(message: prs.PrsTask, why: str | None) -> None:
    if why is None:
        with pytest.raises(TaskError, match="other team"):
            robot_task_of(message, Team.MAGENTA)
    else:
        with pytest.raises(TaskError, match=why):
            robot_task_of(message, CYAN)


def test_the_teamservers_report_task_is_refused() -> None:
    msg = prs.PrsTask(teamColor=0, taskId=5, robotId=1)  # type: ignore[arg-type]
    msg.reportAllMachinesTask.report = True
    with pytest.raises(TaskError, match="teamserver does"):
        robot_task_of(msg, CYAN)


@pytest.mark.parametrize(
    ("reason", "skill", "expected"),
    [
        ("no machine found in Z3", None, FailureReason.MACHINE_NOT_FOUND),
        ("not holding a workpiece", None, FailureReason.NO_WORKPIECE),
        ("could not reach Z3 in 10 tries: stuck", MOVE, FailureReason.NAVIGATION_FAILED),
        ("align failed: machine lost", "align", FailureReason.ALIGNMENT_FAILED),
        ("pick failed: gripper failed: OUT_OF_TOLERANCE", "gripper", FailureReason.GRIPPER_FAILED),
        ("pick failed: gripper failed: NOTHING_THERE", "gripper", FailureReason.NO_WORKPIECE),
        ("classify_light failed: no tower", LIGHT, FailureReason.LIGHT_NOT_DETECTED),
        ("prepare_machine failed: timed out after 5 s", PREPARE, FailureReason.MACHINE_NOT_READY),
        (
            "timed out after 30 s waiting for (machine_state C-BS READY-AT-OUTPUT)",
            None,
            FailureReason.MACHINE_NOT_READY,
        ),
    ],
)  # fmt: skip
def test_failure_reasons(reason: str, skill: str | None, expected: FailureReason) -> None:
    assert failure_reason_of(reason, skill) is expected


def test_the_pending_reports_keep_what_is_not_acknowledged() -> None:
    box = PendingReports(CYAN, 2, first_id=100)
    light = LightReading(1, 0, 2, 0.9)
    a = box.light_seen("C-CS1", 10, light, 5.0, 1e9)
    b = box.zone_empty(11, 6.0, 1e9)
    result = box.result(prs.PrsTask(teamColor=0, taskId=3, robotId=2))  # type: ignore[arg-type]
    assert (a.observationId, b.observationId) == (100, 101)
    assert (a.red, a.yellow, a.green, a.machineType) == (1, 0, 2, "CS")
    assert list(box.unacknowledged()) == [a, b, result]
    box.acknowledged(obs.TeamLinkAck(robotId=3, observationIds=[100]))  # another robot's ack
    assert box.pending_observations == 2
    box.acknowledged(obs.TeamLinkAck(robotId=2, observationIds=[100], resultTaskIds=[3]))
    assert list(box.unacknowledged()) == [b]


def test_zone_confidence_is_lowest_on_the_border() -> None:
    assert zone_confidence(1.0, 3.75, 3) == pytest.approx(0.95)
    assert zone_confidence(0.0, 3.75, 3) == pytest.approx(0.5)


def _core() -> AgentCore:
    return AgentCore(Identity("Carologistics", CYAN, 1))


def _drain_team(core: AgentCore) -> list[prs.PrsTask]:
    _robot, team, _refbox = core.drain()
    return [m for m in team if isinstance(m, prs.PrsTask)]


def test_a_second_task_while_busy_is_rejected_and_a_duplicate_ignored() -> None:
    core = _core()
    core.on_task(_task(kind="move", zone=6))
    core.on_task(_task(kind="move", zone=6))  # the same task again: already on it
    other = build_task(CYAN, 6, 1, TaskOptions("move", zone=7))
    core.on_task(other)
    (rejected,) = _drain_team(core)
    assert (rejected.taskId, rejected.executionResult) == (6, prs.PrsTask.FAIL)
    assert rejected.failureReason == prs.REJECTED and "busy with task 5" in rejected.failureText
    assert core.current is not None and core.current.task.task_id == 5


def test_a_cancelled_task_ends_in_fail_cancelled() -> None:
    core = _core()
    core.on_task(_task(kind="move", zone=6))
    core.decide()
    core.on_task(prs.PrsTask(teamColor=0, taskId=5, robotId=1, cancel=True))  # type: ignore[arg-type]
    (result,) = _drain_team(core)
    assert (result.executionResult, result.failureReason) == (prs.PrsTask.FAIL, prs.CANCELLED)
    assert core.current is None and core.executive.intentions == []
    core.on_task(_task(kind="move", zone=6))  # sent again: it missed our result
    (again,) = _drain_team(core)
    assert again == result


def test_nonsense_is_answered_with_rejected() -> None:
    core = _core()
    msg = prs.PrsTask(teamColor=0, taskId=8, robotId=1)  # type: ignore[arg-type]
    msg.getWorkPieceTask.providing_station = "X-BS"
    core.on_task(msg)
    (result,) = _drain_team(core)
    assert result.failureReason == prs.REJECTED and "unknown machine" in result.failureText


def test_machine_states_from_the_team_machine_info_become_facts() -> None:
    core = _core()
    info = MachineInfo_pb2.MachineInfo()
    info.machines.add(name="C-BS", state="PREPARED")
    core.on_machine_info(info)
    assert core.machine_state("C-BS") == "PREPARED"
    info.machines[0].state = "READY-AT-OUTPUT"
    core.on_machine_info(info)
    facts = core.executive.database.facts("machine_state")
    assert [f.args for f in facts] == [("C-BS", "READY-AT-OUTPUT")]


def test_the_teams_belief_gives_way_points_to_machines_never_seen() -> None:
    core = _core()
    belief = obs.TeamFieldBelief()
    entry = belief.machines.add(name="C-CS1", zone=24, probability=0.9)
    entry.pose.x, entry.pose.y, entry.pose.ori = -5.0, 5.25, 0.0
    entry.pose.timestamp.sec, entry.pose.timestamp.nsec = 0, 0
    core.on_field_belief(belief)
    assert core.low.waypoints.exists("C-CS1-input")
    assert core.low.machines.in_zone(24) == []  # a belief is no sighting
    assert not core.low.in_view("C-CS1")


def test_a_belief_without_a_pose_gives_the_zone_to_look_in() -> None:
    core = _core()
    belief = obs.TeamFieldBelief()
    belief.machines.add(name="C-BS", zone=9, probability=1.0, certain=True)
    core.on_field_belief(belief)
    assert not core.low.waypoints.exists("C-BS-output")
    assert core.low.machines.believed_zone("C-BS") == 9
    assert core.low.machines.believed_zone("C-DS") is None


def test_an_idle_robot_at_a_machine_goes_to_park_and_a_task_stops_it() -> None:
    from field_model import Pose2D

    core = _core()
    core.low.machines.believe("C-BS", Pose2D(5.0, 4.5, math.pi))
    goal = core.low.waypoints.resolve("C-BS-output")
    assert goal is not None
    core.low.perceive(0.0, Pose2D(goal.x, goal.y, 0.0))
    for t in (1.0, 4.0):
        core.now = t
        core.decide()
        assert core.parking is None  # not idle long enough
    core.now = 5.5
    core.decide()
    assert core.parking is not None and core.parking.name == "park"
    core.on_task(_task(kind="move", zone=6))
    assert core.parking is None
    assert [i.name for i in core.executive.intentions] == ["task-5"]


def test_a_prepare_took_only_when_the_station_shows_its_own_result() -> None:
    """A base station dispenses at once; any other station waits PREPARED. A delivery station
    still PROCESSING another robot's product has ignored the prepare: not prepared."""
    states: dict[str, str] = {}
    ds, bs = PreparedCheck("C-DS", states.get), PreparedCheck("C-BS", states.get)
    states.update({"C-DS": "PROCESSING", "C-BS": "PROCESSING"})
    assert ds.update(1.0).status is SkillStatus.RUNNING
    assert bs.update(1.0).status is SkillStatus.SUCCESS
    states["C-DS"] = "IDLE"
    assert ds.update(2.0).status is SkillStatus.RUNNING
    states["C-DS"] = "PREPARED"
    assert ds.update(3.0).status is SkillStatus.SUCCESS
    states["C-RS1"] = "READY-AT-OUTPUT"
    assert PreparedCheck("C-RS1", states.get).update(4.0).status is SkillStatus.RUNNING
    states["C-CS1"] = "DOWN"
    assert PreparedCheck("C-CS1", states.get).update(4.0).status is SkillStatus.FAIL
