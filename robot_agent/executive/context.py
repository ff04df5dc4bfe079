"""What every running goal shares: its status, the context it is ticked in, the events it
records and the facts that record failures."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from robot_agent.executive.database import DatabaseError, FactDatabase
from robot_agent.executive.goals import Outcome, failure
from robot_agent.executive.plans import PlanLibrary
from robot_agent.executive.skills import SkillRunner
from robot_agent.executive.terms import Var, fact

#: ``(skill_failed skill args reason where pose time)``: asserted whenever a skill fails.
#: ``where`` is the chain of plans that called it ("explore_zone/fail_safe_waypoint"), ``pose``
#: the robot's (x, y, yaw) from the ``robot_pose`` fact at that moment, or None.
SKILL_FAILED = "skill_failed"
#: ``(plan_failed plan reason where time)``: asserted whenever a plan body fails.
PLAN_FAILED = "plan_failed"
#: ``(robot_pose x y yaw)``: kept up to date by the agent's shell; read for failure facts.
ROBOT_POSE = "robot_pose"

MAX_EVENTS = 10_000

_X, _Y, _YAW = Var[float]("_x"), Var[float]("_y"), Var[float]("_yaw")


class Status(enum.Enum):
    RUNNING = "RUNNING"
    SUCCESS = "SUCCESS"
    FAILURE = "FAILURE"


@dataclass(frozen=True, slots=True)
class ExecutionEvent:
    """Something the executive did, for the shell's log: ``kind`` is one of plan_started,
    plan_succeeded, plan_failed, skill_started, skill_succeeded, skill_failed, interrupted."""

    time: float
    intention: int
    kind: str
    where: str
    what: str
    detail: str = ""


@dataclass(slots=True)
class Context:
    """What a step may use while it is ticked."""

    database: FactDatabase
    library: PlanLibrary
    skills: SkillRunner
    now: float = 0.0
    intention: int = 0
    events: list[ExecutionEvent] = field(default_factory=list)

    def record(self, kind: str, path: tuple[str, ...], what: str, detail: str = "") -> None:
        self.events.append(
            ExecutionEvent(self.now, self.intention, kind, where(path), what, detail)
        )

    def robot_pose(self) -> tuple[float, float, float] | None:
        b = self.database.holds(fact(ROBOT_POSE, _X, _Y, _YAW))
        return None if b is None else (b[_X], b[_Y], b[_YAW])


class Step:
    """A goal being pursued; ``outcome`` is set once it finished."""

    def __init__(self, path: tuple[str, ...]) -> None:
        self.path = path
        self.outcome: Outcome | None = None

    @property
    def status(self) -> Status:
        if self.outcome is None:
            return Status.RUNNING
        return Status.SUCCESS if self.outcome.ok else Status.FAILURE

    def tick(self, ctx: Context) -> Status:
        if self.outcome is None:
            try:
                self.outcome = self._update(ctx)
            except DatabaseError as exc:
                self.outcome = failure(str(exc))
        return self.status

    def _update(self, ctx: Context) -> Outcome | None:
        raise NotImplementedError

    def deadline(self) -> float | None:
        """The earliest time at which a timeout below this step expires, if any."""
        return None

    def interrupt(self, ctx: Context) -> None:
        """Stop what runs below, keep the place; the next tick resumes."""

    def abort(self, ctx: Context) -> None:
        """Stop for good."""
        if self.outcome is None:
            self.outcome = failure("aborted")


def where(path: tuple[str, ...]) -> str:
    """The chain of plans of a step, for failure facts and events: ``a/b/c``."""
    return "/".join(path) or "-"
