"""The agent answers every task and cancel (docs/team-link.md): what it cannot or must not run
is refused at once with FAIL REJECTED and a reason (nothing is started, nothing retried); it
refuses a belief that is not finite or off the field; it says which task kinds it runs; and it
drops what the teamserver refused instead of sending it again."""

from __future__ import annotations

import math

import pytest

from field_model import Team
from robot_agent.shell.core import AgentCore, Identity
from robot_agent.shell.pending_reports import PendingReports
from robot_agent.shell.tasks import CAPABILITIES
from robot_agent.task_sender import TaskOptions, build_task
from teamserver.tasks import TaskKind as ServerKind
from teamserver.team_link import kinds_of
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs

CYAN = Team.CYAN


def _core() -> AgentCore:
    return AgentCore(Identity("Carologistics", CYAN, 1))


def _task(task_id: int = 5, robot: int = 1, **options: object) -> prs.PrsTask:
    return build_task(CYAN, task_id, robot, TaskOptions(**options))  # type: ignore[arg-type]


def _answers(core: AgentCore) -> list[prs.PrsTask]:
    _robot, team, _refbox = core.drain()
    return [m for m in team if isinstance(m, prs.PrsTask)]


def _rejected(core: AgentCore, msg: prs.PrsTask) -> prs.PrsTask:
    """Send ``msg``; the one answer must be FAIL REJECTED from robot 1, nothing started."""
    core.on_task(msg)
    (answer,) = _answers(core)
    assert (answer.taskId, answer.robotId) == (msg.taskId, 1)
    assert answer.executionResult == prs.PrsTask.FAIL and answer.failureReason == prs.REJECTED
    assert core.current is None and core.executive.intentions == []
    return answer


def _move_to(x: float, y: float, ori: float = 0.0) -> prs.PrsTask:
    msg = prs.PrsTask(teamColor=0, taskId=5, robotId=1)  # type: ignore[arg-type]
    msg.moveTask.x, msg.moveTask.y, msg.moveTask.ori = x, y, ori
    return msg


def _move_via(waypoint: str) -> prs.PrsTask:
    msg = prs.PrsTask(teamColor=0, taskId=5, robotId=1)  # type: ignore[arg-type]
    msg.moveTask.waypoint = waypoint
    return msg


def test_a_task_with_two_sub_tasks_is_refused_not_half_run() -> None:
    msg = _task(kind="move", zone=6)
    msg.exploreTask.CopyFrom(prs.ExploreMachineTask(machine="C-CS1", side="input", zoneId="Z7"))
    answer = _rejected(_core(), msg)
    assert "2 sub-tasks" in answer.failureText


@pytest.mark.parametrize(
    ("msg", "why"),
    [
        (_move_to(math.nan, 1.0), "not finite"),
        (_move_to(1.0, math.inf), "not finite"),
        (_move_to(1.0, 2.0, math.nan), "not finite"),
        (_move_to(1e9, 1e9), "off the field"),
        (_move_via("C-NOWHERE"), "unknown way-point"),
        (_move_via("Z99"), "unknown way-point"),
        (_move_via("x" * 10_000), "unknown way-point"),
    ],
    ids=["NaN x", "infinite y", "NaN heading", "(1e9, 1e9)", "unknown", "Z99", "endless"],
)
def test_an_invalid_move_target_is_refused_at_once(msg: prs.PrsTask, why: str) -> None:
    answer = _rejected(_core(), msg)
    assert why in answer.failureText and len(answer.failureText) < 200


def test_valid_move_targets_still_run() -> None:
    for msg in (_move_to(-5.5, 0.5, 1.0), _move_via("C-CS1-input"), _move_via("C-START2")):
        core = _core()
        core.on_task(msg)
        assert core.current is not None and _answers(core) == []


def test_a_reused_id_with_another_task_is_refused_and_the_running_one_goes_on() -> None:
    core = _core()
    core.on_task(_task(kind="move", zone=6))
    core.on_task(_task(kind="move", zone=6))  # the same task again: no answer, already on it
    assert _answers(core) == []
    core.on_task(_task(kind="move", zone=9))  # same id, other content
    (answer,) = _answers(core)
    assert answer.failureReason == prs.REJECTED and "reused" in answer.failureText
    assert core.current is not None and core.current.task.waypoint == "Z6"


def test_a_reused_id_of_a_finished_task_is_refused_not_answered_with_the_old_result() -> None:
    core = _core()
    core.on_task(_task(kind="move", zone=6))
    core.on_task(prs.PrsTask(teamColor=0, taskId=5, robotId=1, cancel=True))  # type: ignore[arg-type]
    (cancelled,) = _answers(core)
    assert cancelled.failureReason == prs.CANCELLED
    core.on_task(_task(kind="explore", zone=3))  # id 5 again, another task
    (answer,) = _answers(core)
    assert answer.failureReason == prs.REJECTED and "reused" in answer.failureText


def test_a_task_for_another_robot_is_answered_not_ignored() -> None:
    answer = _rejected(_core(), _task(robot=2, kind="move", zone=6))
    assert "for robot 2" in answer.failureText


def test_a_cancel_of_a_task_it_does_not_run_is_answered() -> None:
    core = _core()
    core.on_task(prs.PrsTask(teamColor=0, taskId=42, robotId=1, cancel=True))  # type: ignore[arg-type]
    (answer,) = _answers(core)
    assert (answer.taskId, answer.executionResult) == (42, prs.PrsTask.FAIL)
    assert answer.failureReason == prs.CANCELLED and "no task 42" in answer.failureText
    rejected = _rejected(core, _move_via("C-NOWHERE"))  # a finished (refused) task 5 ...
    core.on_task(prs.PrsTask(teamColor=0, taskId=5, robotId=1, cancel=True))  # type: ignore[arg-type]
    (again,) = _answers(core)
    assert again == rejected  # ... cancelled: its result again


def _belief(name: str, x: float, y: float, ori: float = 0.0) -> obs.TeamFieldBelief:
    belief = obs.TeamFieldBelief()
    entry = belief.machines.add(name=name, zone=24, probability=0.9)
    entry.pose.x, entry.pose.y, entry.pose.ori = x, y, ori
    entry.pose.timestamp.sec, entry.pose.timestamp.nsec = 0, 0
    return belief


@pytest.mark.parametrize(
    "pose",
    [(math.nan, 5.25, 0.0), (-5.0, math.inf, 0.0), (-5.0, 5.25, math.nan), (1e9, 1e9, 0.0)],
    ids=["NaN x", "infinite y", "NaN heading", "(1e9, 1e9)"],
)
def test_a_belief_that_is_not_finite_or_off_the_field_is_refused(
    pose: tuple[float, float, float],
) -> None:
    core = _core()
    core.on_field_belief(_belief("C-CS1", *pose))
    assert not core.low.waypoints.exists("C-CS1-input")
    assert core.low.machines.believed_zone("C-CS1") is None
    assert any(e == "belief refused" and f["machine"] == "C-CS1" for e, f in core.notes)
    core.on_field_belief(_belief("C-CS1", -5.0, 5.25))  # a finite one is still taken
    assert core.low.waypoints.exists("C-CS1-input")


def test_the_agent_says_which_task_kinds_it_runs_after_its_beacon() -> None:
    core = _core()
    core.on_teamserver_connected()
    _robot, team, _refbox = core.drain()
    assert type(team[0]).__name__ == "BeaconSignal"
    caps = team[1]
    assert isinstance(caps, prs.RobotCapabilities)
    assert (caps.teamColor, caps.robotId, list(caps.kinds)) == (0, 1, list(CAPABILITIES))
    kinds = kinds_of(caps)  # as the teamserver reads it
    assert ServerKind.REPORT_ALL not in kinds and ServerKind.EXPLORE in kinds
    assert len(kinds) == len(ServerKind) - 1


def test_what_the_teamserver_refused_is_dropped_not_sent_again() -> None:
    core = _core()
    box: PendingReports = core.reports
    sent = box.zone_empty(11, 6.0, 1e9)
    result = box.result(prs.PrsTask(teamColor=0, taskId=3, robotId=1))  # type: ignore[arg-type]
    keep = box.zone_empty(12, 7.0, 1e9)
    ack = obs.TeamLinkAck(robotId=1)
    ack.refused.add(observationId=sent.observationId, reason=obs.OUT_OF_RANGE, text="no")
    ack.refused.add(resultTaskId=3, reason=obs.STORE_REFUSED, text="no")
    core.on_ack(ack)
    assert list(box.unacknowledged()) == [keep] and result not in list(box.unacknowledged())
    notes = [f for e, f in core.notes if e == "refused by the teamserver"]
    assert [n["reason"] for n in notes] == ["OUT_OF_RANGE", "STORE_REFUSED"]
