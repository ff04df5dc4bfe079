"""The one interface of every scheduler: a free robot asks, a task (with its reason) comes back.

A scheduler is I/O-free and clock-free: ``now`` is the game time in seconds, passed in. Besides
tasks it proposes machine reports (exploration) and says which machines must be prepared when a
task goes out (production). The dispatcher (:mod:`teamserver.dispatch`) owns task ids, robots
and re-queueing; the scheduler only decides. A scheduler may declare ``kinds``, the task kinds
it hands out (a frozenset of TaskKind); the dispatcher does not ask it for a robot that may run
none of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from teamserver.machines import Prepare
from teamserver.tasks import TaskResult, TaskSpec


@dataclass(frozen=True, slots=True)
class Decision:
    """A task for a robot, why it was chosen, and what must be prepared for it.

    ``key`` is the scheduler's own handle (a zone, a product step); ``robot`` pins the task to
    one robot (it holds the workpiece), ``None`` lets any robot take it."""

    spec: TaskSpec
    reason: str
    key: str = ""
    prepares: tuple[Prepare, ...] = ()
    robot: int | None = None


@dataclass(frozen=True, slots=True)
class ReportEntry:
    """One MachineReport entry to send: zone and/or type string of one machine."""

    machine: str
    zone: int | None
    type: str | None
    reason: str


class Scheduler(Protocol):
    """What the dispatcher needs from a scheduler."""

    name: str

    def next_task(self, robot: int, now: float) -> Decision | None:
        """A task for a free robot, or None if there is nothing for it now."""
        ...

    def task_done(self, decision: Decision, result: TaskResult, now: float) -> None:
        """The robot finished the task (success or failure)."""
        ...

    def task_returned(self, decision: Decision, now: float) -> Decision | None:
        """The task's robot was lost: the decision to queue for another robot, or None when
        the scheduler plans anew."""
        ...

    def reports(self, now: float) -> list[ReportEntry]:
        """Machine report entries that are due now (each is proposed once)."""
        ...
