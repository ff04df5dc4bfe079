"""How long a robot may take for a task, and how long a robot waits after refusing one. No I/O.

Every task has a deadline in game seconds after it was sent (:data:`DEADLINES`, per task kind;
docs/team-link.md, "Task deadlines"): a robot that has not answered by then loses the task to the
queue. A robot that answers FAIL REJECTED, or misses a deadline, is not given a task of that kind
again for a while (:class:`Backoff`: doubling per time in a row, bounded), so a robot that cannot
run a kind is not sent one every tick. All times are game seconds, passed in.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from teamserver.tasks import TaskKind

#: game seconds from sending a task to its deadline; the agent's own worst cases (its plans'
#: timeouts, robot_agent/plans/timing.py) fit inside with a margin, a robot that stopped
#: working does not keep its task for the rest of the phase
DEADLINES: dict[TaskKind, float] = {
    TaskKind.EXPLORE: 90.0,
    TaskKind.REPORT_ALL: 30.0,
    TaskKind.MOVE: 60.0,
    TaskKind.GET_WORKPIECE: 150.0,
    TaskKind.DISPOSE: 150.0,
    TaskKind.PREPARE_CAP: 180.0,
    TaskKind.DELIVER: 180.0,
    TaskKind.MOUNT_CAP: 240.0,
    TaskKind.FEED_SLIDE: 240.0,
    TaskKind.MOUNT_RING: 300.0,
}
BACKOFF_FIRST = 2.0  # game seconds after the first refusal in a row
BACKOFF_MAX = 60.0  # the longest wait, however many refusals in a row
ALL_KINDS: frozenset[TaskKind] = frozenset(TaskKind)


@dataclass
class _Strikes:
    count: int = 0
    until: float = float("-inf")


@dataclass
class Backoff:
    """Per robot and task kind: refusals in a row and until when the kind is held back."""

    first: float = BACKOFF_FIRST
    longest: float = BACKOFF_MAX
    _strikes: dict[tuple[int, TaskKind], _Strikes] = field(default_factory=dict)

    def strike(self, robot: int, kind: TaskKind, now: float) -> float:
        """The robot refused (or dropped) a task of this kind: the game time it may get one
        again."""
        s = self._strikes.setdefault((robot, kind), _Strikes())
        s.count += 1
        s.until = now + min(self.longest, self.first * 2 ** (s.count - 1))
        return s.until

    def clear(self, robot: int, kind: TaskKind) -> None:
        """The robot ran a task of this kind (its result was no refusal)."""
        self._strikes.pop((robot, kind), None)

    def held_back(self, robot: int, now: float) -> frozenset[TaskKind]:
        return frozenset(k for (r, k), s in self._strikes.items() if r == robot and now < s.until)
