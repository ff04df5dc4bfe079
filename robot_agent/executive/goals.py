"""Goals a plan body posts, with the OpenPRS operators they stand for (section 5.3.2.2).

=============================  ==========================================  ===============
OpenPRS                        here                                        outcome
=============================  ==========================================  ===============
``(! S)``                      ``achieve("S", ...)``                        plan succeeded
``(? F)``                      ``test("F", X, ...)``                        bindings of X
``(^ (V S (elapsed_time 60)))`` ``wait("S", ..., timeout=60)``              ok, or timed out
``(# S)``                      ``achieve(...) & preserve("S")``             main goal's
``(% S)``                      ``achieve(...) & maintain("S")``             main goal's
``(=> F)``                     ``assert_("F", ...)``                        always ok
``(~> F)``                     ``retract("F", $X)``                         always ok
action                         ``act("skill", arg, ..., timeout=30)``       skill's result
``(! (fail))``                 ``return failure("reason")`` from the body
=============================  ==========================================  ===============

Every goal, once finished, hands the body an ``Outcome``: true when the goal succeeded, with
the reason when it did not, the bindings a test or wait found, and the result a skill returned.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import TypeVar

from robot_agent.executive.terms import EMPTY, Bindings, Fact, Var, fact

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class Outcome:
    """How a goal ended."""

    ok: bool
    reason: str = ""
    bindings: Bindings = EMPTY
    result: Hashable = None

    def __bool__(self) -> bool:
        return self.ok

    def __getitem__(self, var: Var[T]) -> T:
        return self.bindings[var]


def success(result: Hashable = None, bindings: Bindings = EMPTY) -> Outcome:
    """A successful outcome, e.g. ``return success(result=observation)`` from a plan body."""
    return Outcome(True, "", bindings, result)


def failure(reason: str) -> Outcome:
    """A failed outcome with its reason: ``return failure("no machine in front")``."""
    return Outcome(False, reason)


class Goal:
    """Base of all goals. ``main & preserve(F) & maintain(G)`` guards a goal."""

    def __and__(self, guard: Guard) -> Guarded:
        if not isinstance(guard, Guard):
            return NotImplemented
        return Guarded(self, (guard,))


@dataclass(frozen=True, slots=True, eq=False)
class Achieve(Goal):
    """``(! S)``: true if S is in the database, else run an applicable plan for S."""

    goal: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Test(Goal):
    """``(? F)``: true if F holds now; binds F's variables."""

    condition: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Wait(Goal):
    """``(^ S)``: sleep until S holds; with a timeout it ends not-ok once that time passed.
    Without a condition it is a pure delay that ends ok."""

    condition: Fact | None
    timeout: float | None


@dataclass(frozen=True, slots=True, eq=False)
class Assert(Goal):
    """``(=> F)``: write F into the database."""

    item: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Retract(Goal):
    """``(~> F)``: remove every fact matching F."""

    pattern: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Act(Goal):
    """An action: start a low-level skill and poll it until it succeeds or fails."""

    skill: str
    args: tuple[Hashable, ...] = ()
    timeout: float | None = None


class Guard:
    """A condition held during another goal."""

    condition: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Preserve(Guard):
    """``(# S)``: the guarded goal fails as soon as S stops holding."""

    condition: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Maintain(Guard):
    """``(% S)``: when S stops holding, interrupt the guarded goal, achieve S again, resume."""

    condition: Fact


@dataclass(frozen=True, slots=True, eq=False)
class Guarded(Goal):
    """``(& main (# S) (% T))``: a main goal with the conditions held while it runs."""

    main: Goal
    guards: tuple[Guard, ...] = field(default=())

    def __and__(self, guard: Guard) -> Guarded:
        if not isinstance(guard, Guard):
            return NotImplemented
        return Guarded(self.main, (*self.guards, guard))


def _fact(name: str | Fact, args: tuple[Hashable, ...]) -> Fact:
    if isinstance(name, Fact):
        if args:
            raise TypeError("pass either a Fact or a name with arguments, not both")
        return name
    return fact(name, *args)


def achieve(name: str | Fact, *args: Hashable) -> Achieve:
    return Achieve(_fact(name, args))


def test(name: str | Fact, *args: Hashable) -> Test:
    return Test(_fact(name, args))


test.__test__ = False  # type: ignore[attr-defined]  # not a pytest test function


def wait(name: str | Fact | None = None, *args: Hashable, timeout: float | None = None) -> Wait:
    """``wait("gripperState", "ready", timeout=60)``; ``wait(timeout=2)`` only sleeps."""
    if name is None:
        if timeout is None:
            raise TypeError("a wait needs a condition, a timeout or both")
        return Wait(None, timeout)
    return Wait(_fact(name, args), timeout)


def assert_(name: str | Fact, *args: Hashable) -> Assert:
    return Assert(_fact(name, args))


def retract(name: str | Fact, *args: Hashable) -> Retract:
    return Retract(_fact(name, args))


def act(skill: str, *args: Hashable, timeout: float | None = None) -> Act:
    return Act(skill, tuple(args), timeout)


def preserve(name: str | Fact, *args: Hashable) -> Preserve:
    return Preserve(_fact(name, args))


def maintain(name: str | Fact, *args: Hashable) -> Maintain:
    return Maintain(_fact(name, args))
