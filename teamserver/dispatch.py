"""The fleet and its tasks: who is live, who does what, what goes back to the queue (I/O-free).

A robot is live while its link is up and its latest beacon is at most ``robot_timeout`` seconds of
game time old, counted on the game time a GameState confirmed (:meth:`Dispatcher.game_state`): the
teamserver's clock runs on between GameStates at the speed it learnt, and a game that slowed down (a
lockstep world waiting for a slow robot) must not make a robot look silent; and, if
``min_wall_silence`` is set, for at least that many wall seconds. A robot that is not live
is lost: its task goes back to the queue (the scheduler says how) and the next free live robot gets
it, first in line before anything new. A lost robot that beacons again over a live link is
re-attached under its number; if its old task went to someone else, a cancel for it goes out and the
robot is free for new work. A result for a task that is not the robot's current task (re-assigned,
cancelled, unknown) is stale: it is acknowledged (so the robot stops re-sending it) and otherwise
ignored.

Task life (:mod:`teamserver.task_life`): a task not answered by its deadline is taken from its
robot (a cancel goes out) and re-queued; a robot number that attaches again (a new connection
taking over the slot) while its task runs is sent that task again; a robot gets only the task
kinds it announced (RobotCapabilities; all kinds if it announced none), and a kind it answered
FAIL REJECTED, or let pass its deadline, is held back from it for a while (:class:`Backoff`).
A decision the asking robot cannot take goes to the queue, for the next robot that can.

Every call takes ``now``, the game time; :meth:`Dispatcher.tick` returns what to send.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from teamserver.schedulers.base import Decision, Scheduler
from teamserver.task_life import ALL_KINDS, DEADLINES, Backoff
from teamserver.tasks import FailureReason, TaskKind, TaskResult


class TaskStatus(enum.StrEnum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    REQUEUED = "requeued"  # its robot was lost; the decision went back to the queue
    CANCELLED = "cancelled"


@dataclass
class RobotRecord:
    number: int
    name: str = ""
    connected: bool = False
    last_beacon: float = float("-inf")
    task_id: int | None = None
    lost: bool = True
    pose: tuple[float, float, float] | None = None
    kinds: frozenset[TaskKind] | None = None  # announced (RobotCapabilities); None: all
    heard_wall: float = float("-inf")  # wall time of its latest beacon


@dataclass
class TaskRecord:
    task_id: int
    robot: int
    decision: Decision
    sent_at: float
    status: TaskStatus = TaskStatus.RUNNING
    result: TaskResult | None = None


@dataclass(frozen=True, slots=True)
class Assignment:
    """Send this task to this robot."""

    task: TaskRecord


@dataclass(frozen=True, slots=True)
class Cancel:
    """Tell this robot to stop this task."""

    robot: int
    task_id: int
    reason: str


class Verdict(enum.StrEnum):
    ACCEPTED = "accepted"
    STALE = "stale"  # not the robot's current task: ignored
    UNKNOWN = "unknown"


@dataclass
class DispatchEvents:
    """What a tick decided: tasks to send, cancels, status changes to store, robots lost."""

    assignments: list[Assignment] = field(default_factory=list)
    cancels: list[Cancel] = field(default_factory=list)
    changed: list[TaskRecord] = field(default_factory=list)
    lost: list[int] = field(default_factory=list)
    attached: list[int] = field(default_factory=list)
    resent: list[TaskRecord] = field(default_factory=list)  # to a robot that attached again
    expired: list[TaskRecord] = field(default_factory=list)  # deadline missed, re-queued

    def __bool__(self) -> bool:
        return bool(
            self.assignments or self.cancels or self.changed or self.lost or self.attached
            or self.resent or self.expired
        )  # fmt: skip


class Dispatcher:
    """Robots, tasks and the queue of returned decisions, around one exchangeable scheduler."""

    def __init__(
        self,
        scheduler: Scheduler,
        robot_timeout: float = 2.0,
        first_task_id: int = 1,
        wall: Callable[[], float] | None = None,
        min_wall_silence: float = 0.0,
    ) -> None:
        self.scheduler = scheduler
        self.robot_timeout = robot_timeout
        self._wall = wall or (lambda: 0.0)
        self.min_wall_silence = min_wall_silence  # and this many wall s silent to be lost
        self.robots: dict[int, RobotRecord] = {}
        self.tasks: dict[int, TaskRecord] = {}
        self.requeued: deque[Decision] = deque()
        self._next_id = first_task_id
        self._pending = DispatchEvents()
        self._withdrawn: set[int] = set()
        self.paused = False  # no new tasks (outside the phases a scheduler plays)
        self.confirmed: float | None = None  # the game time the latest GameState said
        self._beaconed: set[int] = set()  # robots that beaconed since the latest GameState
        self.deadlines: dict[TaskKind, float] = dict(DEADLINES)
        self.backoff = Backoff()
        self._deflected: dict[int, Decision] = {}  # robot -> the decision it could not take

    # -- robots ----------------------------------------------------------------------------
    def robot(self, number: int) -> RobotRecord:
        if number not in self.robots:
            self.robots[number] = RobotRecord(number)
        return self.robots[number]

    def is_live(self, record: RobotRecord, now: float) -> bool:
        if not record.connected:
            return False
        seen = now if self.confirmed is None else min(now, self.confirmed)
        if seen - record.last_beacon <= self.robot_timeout:
            return True
        # silent long enough in game time; and in wall time (a starved teamserver reads queued
        # GameStates before queued beacons)?
        return self._wall() - record.heard_wall < self.min_wall_silence

    def game_state(self, since: float, shown: float, now: float) -> None:
        """A GameState set the clock to ``now``; it showed ``shown`` just before and ``since``
        right after the GameState before (teamserver.clock). ``now`` is confirmed game time. If
        the clock jumped (``now > shown``), the beacons since the GameState before really came
        over ``since``..``now``: they are re-stamped in proportion (to ``now`` if the clock
        stood still), so a robot that beaconed just before the jump is as fresh as it was; a
        robot silent since before the GameState before keeps its stamp."""
        self.confirmed = now
        beaconed, self._beaconed = self._beaconed, set()
        if not (since <= shown < now):
            return
        for number in beaconed:
            record = self.robots[number]
            if shown > since:
                stretch = (now - since) / (shown - since)
                record.last_beacon = since + (max(record.last_beacon, since) - since) * stretch
            else:
                record.last_beacon = now

    def link_up(self, number: int, now: float) -> None:
        """A connection attached as robot ``number`` (perhaps taking over its slot): a task it
        still runs is sent again on the new connection."""
        record = self.robot(number)
        record.connected = True
        if record.task_id is not None:
            task = self.tasks[record.task_id]
            if task.status is TaskStatus.RUNNING:
                self._pending.resent.append(task)

    def capabilities(self, number: int, kinds: frozenset[TaskKind]) -> None:
        """The task kinds robot ``number`` runs (its latest RobotCapabilities)."""
        self.robot(number).kinds = kinds

    def allowed(self, record: RobotRecord, now: float) -> frozenset[TaskKind]:
        """The kinds a robot may be given now: announced, and not held back."""
        kinds = ALL_KINDS if record.kinds is None else record.kinds
        return kinds - self.backoff.held_back(record.number, now)

    def deadline(self, task: TaskRecord) -> float:
        return task.sent_at + self.deadlines.get(task.decision.spec.kind, 300.0)

    def link_down(self, number: int, now: float) -> None:
        self.robot(number).connected = False
        self._check(self.robot(number), now)

    def beacon(
        self,
        number: int,
        now: float,
        name: str = "",
        pose: tuple[float, float, float] | None = None,
    ) -> None:
        record = self.robot(number)
        record.last_beacon = max(record.last_beacon, now)
        record.heard_wall = self._wall()
        self._beaconed.add(number)
        record.name = name or record.name
        record.pose = pose or record.pose
        self._check(record, now)

    def _check(self, record: RobotRecord, now: float) -> None:
        live = self.is_live(record, now)
        if live and record.lost:
            record.lost = False
            self._pending.attached.append(record.number)
            for task in self.tasks.values():  # it may still work on a task given away
                if (
                    task.robot == record.number
                    and task.status is TaskStatus.REQUEUED
                    and task.task_id not in self._withdrawn
                ):
                    self._withdrawn.add(task.task_id)
                    self._pending.cancels.append(
                        Cancel(record.number, task.task_id, "re-assigned while lost")
                    )
        elif not live and not record.lost:
            record.lost = True
            self._pending.lost.append(record.number)
            self._return_task(record, now)

    def _return_task(self, record: RobotRecord, now: float) -> None:
        if record.task_id is None:
            return
        task = self.tasks[record.task_id]
        record.task_id = None
        if task.status is not TaskStatus.RUNNING:
            return
        task.status = TaskStatus.REQUEUED
        self._pending.changed.append(task)
        again = self.scheduler.task_returned(task.decision, now)
        if again is not None:
            self.requeued.append(again)

    # -- tasks -----------------------------------------------------------------------------
    def restore_task(self, task: TaskRecord, now: float) -> None:
        """A task that was in flight when the teamserver stopped: its robot gets
        ``robot_timeout`` from now to come back with its result (or it is re-queued)."""
        self.tasks[task.task_id] = task
        self._next_id = max(self._next_id, task.task_id + 1)
        if task.status is TaskStatus.RUNNING:
            record = self.robot(task.robot)
            record.task_id = task.task_id
            record.lost = False
            record.last_beacon = max(record.last_beacon, now)

    def reserve_ids(self, after: int) -> None:
        """Never reuse an id up to ``after`` (ids of a previous run of this match)."""
        self._next_id = max(self._next_id, after + 1)

    def result(self, result: TaskResult, now: float) -> Verdict:
        task = self.tasks.get(result.task_id)
        if task is None:
            return Verdict.UNKNOWN
        record = self.robot(result.robot)
        if task.robot != result.robot or record.task_id != task.task_id:
            return Verdict.STALE
        if task.status is not TaskStatus.RUNNING:
            return Verdict.STALE
        task.status = TaskStatus.SUCCEEDED if result.success else TaskStatus.FAILED
        task.result = result
        record.task_id = None
        self._pending.changed.append(task)
        kind = task.decision.spec.kind
        if not result.success and result.reason is FailureReason.REJECTED:
            self.backoff.strike(result.robot, kind, now)
        else:
            self.backoff.clear(result.robot, kind)
        self.scheduler.task_done(task.decision, result, now)
        return Verdict.ACCEPTED

    def _expire(self, task: TaskRecord, now: float) -> None:
        """The task's deadline passed without an answer: its robot loses it, the decision goes
        back to the queue, the robot is told to stop and held back from the kind for a while."""
        task.status = TaskStatus.REQUEUED
        task.result = TaskResult(
            task.task_id, task.robot, False, FailureReason.TIMEOUT, "deadline missed"
        )
        self._pending.changed.append(task)
        self._pending.expired.append(task)
        self._withdrawn.add(task.task_id)
        self._pending.cancels.append(Cancel(task.robot, task.task_id, "deadline missed"))
        record = self.robot(task.robot)
        if record.task_id == task.task_id:
            record.task_id = None
        self.backoff.strike(task.robot, task.decision.spec.kind, now)
        again = self.scheduler.task_returned(task.decision, now)
        if again is not None:
            self.requeued.append(again)

    def replace_scheduler(self, scheduler: Scheduler, now: float, reason: str) -> None:
        """Switch schedulers (a new phase): running tasks are cancelled, the queue cleared."""
        for task in self.tasks.values():
            if task.status is TaskStatus.RUNNING:
                task.status = TaskStatus.CANCELLED
                self._pending.changed.append(task)
                self._pending.cancels.append(Cancel(task.robot, task.task_id, reason))
                record = self.robot(task.robot)
                if record.task_id == task.task_id:
                    record.task_id = None
        self.requeued.clear()
        self.scheduler = scheduler

    def cancel(self, task_id: int, now: float, reason: str) -> None:
        """Withdraw one running task (the scheduler gave up on it)."""
        task = self.tasks.get(task_id)
        if task is None or task.status is not TaskStatus.RUNNING:
            return
        task.status = TaskStatus.CANCELLED
        task.result = TaskResult(task_id, task.robot, False, FailureReason.CANCELLED, reason)
        self._pending.changed.append(task)
        self._pending.cancels.append(Cancel(task.robot, task_id, reason))
        record = self.robot(task.robot)
        if record.task_id == task_id:
            record.task_id = None

    def running(self) -> Iterable[TaskRecord]:
        return (t for t in self.tasks.values() if t.status is TaskStatus.RUNNING)

    def tick(self, now: float) -> DispatchEvents:
        """Detect lost robots, then give every free live robot a task (returned ones first)."""
        for record in list(self.robots.values()):
            self._check(record, now)
        if not self.paused:
            for task in [t for t in self.running() if now >= self.deadline(t)]:
                self._expire(task, now)
            offered: frozenset[TaskKind] = getattr(self.scheduler, "kinds", ALL_KINDS)
            for record in sorted(self.robots.values(), key=lambda r: r.number):
                if record.lost or record.task_id is not None or not self.is_live(record, now):
                    continue
                allowed = self.allowed(record, now)
                decision = self._take_requeued(record.number, allowed)
                # one decision in the queue per robot that could not take it, not one a tick
                waiting = self._deflected.get(record.number)
                if decision is None and allowed & offered and waiting not in self.requeued:
                    decision = self.scheduler.next_task(record.number, now)
                    if decision is not None and decision.spec.kind not in allowed:
                        self.requeued.append(decision)  # for a robot that can take it
                        self._deflected[record.number] = decision
                        continue
                if decision is None:
                    continue
                task = TaskRecord(self._next_id, record.number, decision, now)
                self._next_id += 1
                self.tasks[task.task_id] = task
                record.task_id = task.task_id
                self._pending.assignments.append(Assignment(task))
                self._pending.changed.append(task)
        events, self._pending = self._pending, DispatchEvents()
        return events

    def _take_requeued(self, robot: int, allowed: frozenset[TaskKind]) -> Decision | None:
        for decision in self.requeued:
            if decision.spec.kind not in allowed:
                continue
            if decision.robot is None or decision.robot == robot:
                self.requeued.remove(decision)
                return decision
        return None
