"""Plans (OpenPRS procedures, section 5.3.2.1) and the plan library.

A plan has the five parts of a procedure: an invocation condition (the goal it achieves), a
context (conditions that must hold for it to apply, which may bind more variables), a body,
effects (facts asserted and retracted if and only if the body succeeded) and documentation
(the docstring of the body). The body is a generator that yields goals one after another and
receives each goal's ``Outcome``, so a plan reads top to bottom like the OP graphs of figures
6.7 to 6.9::

    @plan(achieve("gripperOpened"), context=[fact("running")], asserts=[fact("gripperOpened")])
    def open_gripper(b: Bindings) -> Body:
        \"\"\"Open the gripper.\"\"\"
        opened = yield act("gripper", "open", timeout=5)
        if not opened:
            return failure(f"gripper did not open: {opened.reason}")
        return None

A body that runs off its end succeeds; ``return failure(reason)`` ends it failed, ``return
success(result=...)`` hands a value to the goal that invoked the plan.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Generator, Iterable, Iterator, Sequence
from dataclasses import dataclass

from robot_agent.executive.database import FactDatabase
from robot_agent.executive.goals import Achieve, Goal, Outcome
from robot_agent.executive.terms import EMPTY, Bindings, Fact, match

Body = Generator[Goal, Outcome, Outcome | None]
BodyFunction = Callable[[Bindings], Body]


@dataclass(frozen=True, slots=True)
class Plan:
    """A procedure of the plan library."""

    name: str
    invocation: Fact
    body: BodyFunction
    context: tuple[Fact, ...] = ()
    asserts: tuple[Fact, ...] = ()
    retracts: tuple[Fact, ...] = ()
    documentation: str = ""

    def describe(self) -> str:
        """The plan's header as an OP figure prints it (figure 6.7)."""
        lines = [self.name, f"INVOCATION: (! {self.invocation})"]
        if self.context:
            lines.append("CONTEXT: " + " ".join(str(c) for c in self.context))
        effects = [f"(=> {f})" for f in self.asserts] + [f"(~> {f})" for f in self.retracts]
        if effects:
            lines.append("EFFECTS: " + " ".join(effects))
        lines.append(f"DOCUMENTATION: {self.documentation}")
        return "\n".join(lines)

    def applies(self, goal: Fact, database: FactDatabase) -> Bindings | None:
        """The bindings under which this plan applies to a ground goal, or None."""
        b = match(self.invocation, goal, EMPTY)
        if b is None:
            return None
        return _satisfy(self.context, database, b)


def _satisfy(conditions: Sequence[Fact], database: FactDatabase, b: Bindings) -> Bindings | None:
    """First bindings under which all conditions hold (backtracking over alternatives)."""
    if not conditions:
        return b
    head, rest = conditions[0], conditions[1:]
    for extended in database.query(head, b):
        found = _satisfy(rest, database, extended)
        if found is not None:
            return found
    return None


def plan(
    invocation: Achieve,
    *,
    context: Iterable[Fact] = (),
    asserts: Iterable[Fact] = (),
    retracts: Iterable[Fact] = (),
    name: str | None = None,
) -> Callable[[BodyFunction], Plan]:
    """Decorate a body function to make it a plan; its docstring is the documentation."""

    def make(body: BodyFunction) -> Plan:
        return Plan(
            name=name or body.__name__,
            invocation=invocation.goal,
            body=body,
            context=tuple(context),
            asserts=tuple(asserts),
            retracts=tuple(retracts),
            documentation=inspect.cleandoc(body.__doc__ or ""),
        )

    return make


class PlanLibrary:
    """The plans an agent knows, tried in the order they were added."""

    def __init__(self, plans: Iterable[Plan] = ()) -> None:
        self._plans: list[Plan] = []
        for p in plans:
            self.add(p)

    def add(self, new: Plan) -> None:
        if any(p.name == new.name for p in self._plans):
            raise ValueError(f"the library already has a plan named {new.name!r}")
        self._plans.append(new)

    def extend(self, plans: Iterable[Plan]) -> None:
        for p in plans:
            self.add(p)

    def __iter__(self) -> Iterator[Plan]:
        return iter(self._plans)

    def __len__(self) -> int:
        return len(self._plans)

    def get(self, name: str) -> Plan:
        for p in self._plans:
            if p.name == name:
                return p
        raise KeyError(name)

    def applicable(self, goal: Fact, database: FactDatabase) -> list[tuple[Plan, Bindings]]:
        """Plans whose invocation matches the goal and whose context holds, with bindings."""
        found = []
        for p in self._plans:
            b = p.applies(goal, database)
            if b is not None:
                found.append((p, b))
        return found

    def knows(self, goal: Fact) -> bool:
        """True if some plan's invocation matches the goal (context not checked)."""
        return any(match(p.invocation, goal, EMPTY) is not None for p in self._plans)
