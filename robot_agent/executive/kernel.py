"""The executive kernel: database, plan library and task graph (section 5.3.2).

No I/O and no clock of its own: the caller ticks it with the current time (aioquic style),
the kernel advances every intention of its task graph once, and skills are reached only
through the injected ``SkillRunner``. Intentions run concurrently, interleaved tick by tick in
the order they were posted; they share the database, so one can wait for what another asserts.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from robot_agent.executive.context import Context, ExecutionEvent, Status, Step
from robot_agent.executive.database import FactDatabase
from robot_agent.executive.goals import Goal, Outcome
from robot_agent.executive.plans import Plan, PlanLibrary
from robot_agent.executive.skills import SkillRunner
from robot_agent.executive.steps import make_step
from robot_agent.executive.terms import EMPTY, Bindings


@dataclass(eq=False)
class Intention:
    """One root goal of the task graph and the step tree pursuing it."""

    id: int
    name: str
    goal: Goal
    step: Step
    posted_at: float
    finished_at: float | None = field(default=None)

    @property
    def status(self) -> Status:
        return self.step.status

    @property
    def outcome(self) -> Outcome | None:
        return self.step.outcome


class Executive:
    """An I/O-free procedural reasoning executive for one robot."""

    def __init__(
        self,
        library: PlanLibrary | Iterable[Plan],
        skills: SkillRunner,
        database: FactDatabase | None = None,
    ) -> None:
        self.library = library if isinstance(library, PlanLibrary) else PlanLibrary(library)
        self.database = database if database is not None else FactDatabase()
        self._ctx = Context(self.database, self.library, skills)
        self._graph: list[Intention] = []
        self._next_id = 1

    @property
    def now(self) -> float:
        """The time of the last tick."""
        return self._ctx.now

    @property
    def intentions(self) -> list[Intention]:
        """The task graph: intentions not finished yet, in the order they run."""
        return list(self._graph)

    def post(self, goal: Goal, name: str = "", bindings: Bindings = EMPTY) -> Intention:
        """Add a root goal to the task graph; it starts at the next tick."""
        ident = self._next_id
        self._next_id += 1
        step = make_step(goal, bindings, ())
        intention = Intention(ident, name or f"intention-{ident}", goal, step, self._ctx.now)
        self._graph.append(intention)
        return intention

    def tick(self, now: float) -> list[Intention]:
        """Advance every intention once at time ``now``; the ones that finished now."""
        if now < self._ctx.now:
            raise ValueError(f"time went backwards: {now} < {self._ctx.now}")
        self._ctx.now = now
        finished = []
        for intention in list(self._graph):
            self._ctx.intention = intention.id
            if intention.step.tick(self._ctx) is not Status.RUNNING:
                intention.finished_at = now
                finished.append(intention)
        for intention in finished:
            self._graph.remove(intention)
        return finished

    def drain_events(self) -> list[ExecutionEvent]:
        """What the executive did since the last call, oldest first (for the shell's log)."""
        events, self._ctx.events = self._ctx.events, []
        return events

    def next_deadline(self) -> float | None:
        """The earliest time a wait or a skill's timeout expires, or None. Skills are polled
        at every tick; when none runs, the caller need not tick before this time unless the
        database changed."""
        times = [t for i in self._graph if (t := i.step.deadline()) is not None]
        return min(times) if times else None

    def drop(self, intention: Intention) -> None:
        """Abort an intention (its skills are cancelled) and remove it from the task graph."""
        if intention in self._graph:
            self._ctx.intention = intention.id
            intention.step.abort(self._ctx)
            intention.finished_at = self._ctx.now
            self._graph.remove(intention)
