"""The dispatcher: liveness on game time, re-queue within the timeout, re-attach, stale results."""

from __future__ import annotations

from field_model import Team
from teamserver.dispatch import TaskStatus, Verdict
from teamserver.knowledge import KnowledgeBase
from teamserver.schedulers.base import Decision
from teamserver.schedulers.exploration import ExplorationScheduler
from teamserver.tasks import TaskKind, TaskResult, TaskSpec
from tests.support.dispatch_fleet import StandInScheduler, fleet


def test_free_live_robots_get_tasks_with_unique_ids() -> None:
    d = fleet(2)
    events = d.tick(0.0)
    assert [a.task.robot for a in events.assignments] == [1, 2]
    assert len({a.task.task_id for a in events.assignments}) == 2
    assert events.attached == [1, 2]
    assert not d.tick(0.5).assignments  # both busy


class TwoTasks(StandInScheduler):
    """A scheduler with exactly two tasks to give."""

    name = "two"

    def __init__(self) -> None:
        self.left = [Decision(TaskSpec(TaskKind.EXPLORE, zone=z), "test") for z in (5, 6)]

    def next_task(self, robot: int, now: float) -> Decision | None:
        return self.left.pop(0) if self.left else None


def test_a_silent_robot_loses_its_task_to_a_free_one_within_three_seconds() -> None:
    d = fleet(2)
    d.scheduler = TwoTasks()
    [a1, a2] = d.tick(0.0).assignments
    zone1 = a1.task.decision.spec.zone
    d.beacon(2, 1.0)
    d.result(TaskResult(a2.task.task_id, 2, True), 1.0)  # robot 2 is free again
    assert not d.tick(1.0).assignments  # and has nothing to do
    t = 1.0
    given_to_2 = None
    while t <= 3.0 and given_to_2 is None:
        d.beacon(2, t)
        for a in d.tick(t).assignments:
            if a.task.robot == 2 and a.task.decision.spec.zone == zone1:
                given_to_2 = t
        t += 0.1
    assert given_to_2 is not None and given_to_2 <= 3.0
    assert d.tasks[a1.task.task_id].status is TaskStatus.REQUEUED


def test_link_down_loses_the_robot_at_once() -> None:
    d = fleet(1)
    [a] = d.tick(0.0).assignments
    d.link_down(1, 0.1)
    events = d.tick(0.1)
    assert events.lost == [1] and d.tasks[a.task.task_id].status is TaskStatus.REQUEUED


def test_a_robot_that_comes_back_is_reattached_told_to_cancel_and_its_stale_result_ignored() -> (
    None
):
    d = fleet(2)
    [a1, _a2] = d.tick(0.0).assignments
    d.beacon(2, 2.5)
    events = d.tick(2.5)  # robot 1 silent for 2.5 s > 2 s
    assert events.lost == [1]
    d.link_up(1, 3.0)
    d.beacon(1, 3.0)
    events = d.tick(3.0)
    assert events.attached == [1]
    assert [(c.robot, c.task_id) for c in events.cancels] == [(1, a1.task.task_id)]
    assert d.result(TaskResult(a1.task.task_id, 1, True), 3.1) is Verdict.STALE
    assert d.result(TaskResult(999, 1, True), 3.1) is Verdict.UNKNOWN
    assert events.assignments and events.assignments[0].task.robot == 1  # free for new work


def test_replacing_the_scheduler_cancels_running_tasks() -> None:
    d = fleet(1)
    [a] = d.tick(0.0).assignments
    d.replace_scheduler(ExplorationScheduler(KnowledgeBase(Team.CYAN)), 1.0, "production")
    events = d.tick(1.0)
    assert [(c.task_id, c.reason) for c in events.cancels] == [(a.task.task_id, "production")]
    assert d.result(TaskResult(a.task.task_id, 1, True), 1.1) is Verdict.STALE
