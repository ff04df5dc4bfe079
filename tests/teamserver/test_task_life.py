"""Task life in the dispatcher, and through the core's team-link messages: deadlines, a slot
taken over, capabilities, REJECTED back-off."""

from __future__ import annotations

import itertools

from field_model import Team
from teamserver.core import TeamCore
from teamserver.dispatch import TaskStatus, Verdict
from teamserver.schedulers.base import Decision
from teamserver.store.memory import MemoryRecord
from teamserver.task_life import BACKOFF_MAX, DEADLINES, Backoff
from teamserver.tasks import FailureReason, TaskKind, TaskResult, TaskSpec
from teamserver.team_link import capabilities_message
from tests.support.dispatch_fleet import StandInScheduler, fleet
from tests.support.team_core import beacon, core, tasks
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs


class Endless(StandInScheduler):
    """A production-like scheduler: always one more task of ``kind``."""

    name = "endless"

    def __init__(self, kind: TaskKind = TaskKind.GET_WORKPIECE) -> None:
        self.kind = kind
        self.given = 0

    def next_task(self, robot: int, now: float) -> Decision | None:
        self.given += 1
        return Decision(TaskSpec(self.kind, machine="C-BS"), "test", key=str(self.given))


def test_a_robot_that_beacons_but_never_answers_loses_its_task_at_the_deadline() -> None:
    d = fleet(2)
    [a1, a2] = d.tick(0.0).assignments
    d.result(TaskResult(a2.task.task_id, 2, False, FailureReason.MACHINE_NOT_FOUND), 1.0)
    deadline = DEADLINES[TaskKind.EXPLORE]
    t, events = 0.0, None
    while t < deadline + 1.0:
        t += 0.5
        for robot in (1, 2):
            d.beacon(robot, t)  # both stay live
        events = d.tick(t)
        if events.expired:
            break
        for a in events.assignments:  # robot 2 answers everything at once
            d.result(TaskResult(a.task.task_id, 2, False, FailureReason.MACHINE_NOT_FOUND), t)
    assert events is not None and [x.task_id for x in events.expired] == [a1.task.task_id]
    assert deadline <= t <= deadline + 0.5
    assert d.tasks[a1.task.task_id].status is TaskStatus.REQUEUED
    assert [(c.robot, c.task_id) for c in events.cancels] == [(1, a1.task.task_id)]
    # the zone goes to robot 2 (robot 1 is held back from exploring for a while)
    zone = a1.task.decision.spec.zone
    assert [(a.task.robot, a.task.decision.spec.zone) for a in events.assignments] == [(2, zone)]
    assert d.result(TaskResult(a1.task.task_id, 1, True), t) is Verdict.STALE


def test_a_connection_that_takes_over_the_slot_gets_the_running_task_again() -> None:
    d = fleet(1)
    [a] = d.tick(0.0).assignments
    d.link_up(1, 5.0)  # a second connection with number 1: the robot server closed the first
    d.beacon(1, 5.0)
    events = d.tick(5.0)
    assert [t.task_id for t in events.resent] == [a.task.task_id]
    assert not events.assignments and d.tasks[a.task.task_id].status is TaskStatus.RUNNING


def test_a_robot_gets_only_the_kinds_it_announced() -> None:
    d = fleet(2)
    d.capabilities(1, frozenset({TaskKind.MOVE}))
    events = d.tick(0.0)
    assert [a.task.robot for a in events.assignments] == [2]  # robot 1 does not explore
    d.capabilities(1, frozenset({TaskKind.MOVE, TaskKind.EXPLORE}))
    assert [a.task.robot for a in d.tick(0.1).assignments] == [1]


def test_a_decision_the_robot_cannot_take_waits_for_one_that_can() -> None:
    d = fleet(2)
    d.scheduler = Endless(TaskKind.MOVE)
    d.capabilities(1, frozenset({TaskKind.EXPLORE}))
    [a] = d.tick(0.0).assignments
    # the move asked for robot 1 went to the queue and robot 2 took it from there first
    assert a.task.robot == 2 and a.task.decision.key == "1" and not d.requeued
    assert not d.tick(1.0).assignments and [x.key for x in d.requeued] == ["2"]
    assert not d.tick(1.2).assignments and [x.key for x in d.requeued] == ["2"]  # not one a tick
    d.result(TaskResult(a.task.task_id, 2, True), 1.5)
    [again] = d.tick(1.5).assignments
    assert again.task.robot == 2 and again.task.decision.key == "2"  # the queued one first


def test_a_rejecting_robot_backs_off_instead_of_looping() -> None:
    d = fleet(1)
    d.scheduler = Endless()
    sent: list[float] = []
    t = 0.0
    while t < 122.0:  # the reported 539 tasks in 122 game s, one every 50 ms
        d.beacon(1, t)
        for a in d.tick(t).assignments:
            sent.append(t)
            d.result(TaskResult(a.task.task_id, 1, False, FailureReason.REJECTED, "no"), t)
        t += 0.05
    gaps = [b - a for a, b in itertools.pairwise(sent)]
    assert len(sent) <= 8
    assert all(later >= earlier - 0.06 for earlier, later in itertools.pairwise(gaps))
    assert gaps[0] >= 2.0 - 0.06 and max(gaps) <= BACKOFF_MAX + 0.06


def test_a_success_clears_the_back_off_and_it_is_per_kind() -> None:
    b = Backoff(first=2.0, longest=10.0)
    assert [b.strike(1, TaskKind.DELIVER, 0.0) for _ in range(5)] == [2.0, 4.0, 8.0, 10.0, 10.0]
    assert b.held_back(1, 9.9) == {TaskKind.DELIVER} and b.held_back(2, 0.0) == frozenset()
    assert b.held_back(1, 10.0) == frozenset()
    b.clear(1, TaskKind.DELIVER)
    assert b.strike(1, TaskKind.DELIVER, 20.0) == 22.0


# -- the same through the core: the team-link messages in and out --------------------------------
def _core_with(robots: tuple[int, ...]) -> TeamCore:
    c = core(MemoryRecord())
    for robot in robots:
        c.robot_connected(robot, 0.0)
        c.on_robot(robot, beacon(robot), 0.0)
    return c


def test_a_robot_that_announces_only_moves_gets_no_explore_task_over_the_link() -> None:
    c = _core_with((1, 2))
    c.on_robot(1, capabilities_message(Team.CYAN, 1, [TaskKind.MOVE]), 0.0)
    sent = tasks(c.tick(0.1))
    assert list(sent) == [2] and sent[2].HasField("exploreTask")
    c.on_robot(1, capabilities_message(Team.CYAN, 1, [TaskKind.MOVE, TaskKind.EXPLORE]), 0.2)
    assert list(tasks(c.tick(0.3))) == [1]


def test_a_robot_number_that_attaches_again_is_sent_its_task_again() -> None:
    c = _core_with((1,))
    [(_, first)] = tasks(c.tick(0.1)).items()
    c.robot_connected(1, 5.0)  # a new connection took the slot over
    c.on_robot(1, beacon(1), 5.0)
    again = tasks(c.tick(5.1))
    assert list(again) == [1] and again[1] == first


def _fail(task: prs.PrsTask) -> prs.PrsTask:
    return prs.PrsTask(
        teamColor=0, taskId=task.taskId, robotId=task.robotId, executionResult=prs.PrsTask.FAIL,
        failureReason=prs.MACHINE_NOT_FOUND,
    )  # fmt: skip


def test_a_missed_deadline_cancels_the_task_and_gives_it_to_another_robot() -> None:
    c = _core_with((1, 2))
    sent = tasks(c.tick(0.1))
    first = sent[1]  # robot 1 beacons on but never answers; robot 2 answers everything at once
    deadline, t = DEADLINES[TaskKind.EXPLORE], 0.1
    cancels: list[prs.PrsTask] = []
    zones_to_2: list[str] = []
    while t < deadline + 5.0 and not (cancels and first.exploreTask.zoneId in zones_to_2):
        for robot in (1, 2):
            c.on_robot(robot, beacon(robot), t)
        if 2 in sent:
            c.on_robot(2, _fail(sent[2]), t)
        t += 0.25
        out = c.tick(t)
        sent = tasks(out)
        cancels += [m for _, m in out.to_robots if isinstance(m, prs.PrsTask) and m.cancel]
        if cancels and 2 in sent:
            zones_to_2.append(sent[2].exploreTask.zoneId)
    assert [(m.taskId, m.robotId) for m in cancels] == [(first.taskId, 1)]
    assert first.exploreTask.zoneId in zones_to_2 and t <= deadline + 5.0
