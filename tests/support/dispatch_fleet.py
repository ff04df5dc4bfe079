"""A dispatcher with live robots, and a stand-in scheduler for the dispatcher's tests."""

from __future__ import annotations

from field_model import Team
from teamserver.dispatch import Dispatcher
from teamserver.knowledge import KnowledgeBase
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.schedulers.exploration import ExplorationScheduler
from teamserver.tasks import TaskResult


def fleet(n: int = 2, timeout: float = 2.0) -> Dispatcher:
    """An exploration dispatcher (O_min 1) whose robots 1..n are linked and beaconing at 0."""
    kb = KnowledgeBase(Team.CYAN)
    kb.set_exploration_info({Team.CYAN: range(1, 13)}, {})
    d = Dispatcher(ExplorationScheduler(kb, o_min=1), robot_timeout=timeout)
    for robot in range(1, n + 1):
        d.link_up(robot, 0.0)
        d.beacon(robot, 0.0)
    return d


class StandInScheduler:
    """A scheduler that hands out nothing, takes results without a word and wants a returned
    task back; a test's subclass says what ``next_task`` gives."""

    name = "stand-in"

    def next_task(self, robot: int, now: float) -> Decision | None:
        return None

    def task_done(self, decision: Decision, result: TaskResult, now: float) -> None:
        pass

    def task_returned(self, decision: Decision, now: float) -> Decision | None:
        return decision

    def reports(self, now: float) -> list[ReportEntry]:
        return []
