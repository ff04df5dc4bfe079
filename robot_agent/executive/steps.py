"""Running goals: one step object per posted goal, ticked until it has an outcome.

The lifecycle follows py_trees behaviours: a step is ticked once per executive tick and then
is RUNNING, SUCCESS or FAILURE. ``interrupt`` stops whatever runs below a step (skills are
cancelled) but keeps its place, so that the next tick resumes it; a skill interrupted this way
is started again from the beginning, since skills in general cannot be paused (navigation
re-plans from where the robot is anyway). ``abort`` stops a step for good.

Goals that take no time (test, assert, retract) finish in the tick they are reached, so a plan
runs on to its next goal that takes time within one tick.
"""

from __future__ import annotations

from collections.abc import Hashable

from robot_agent.executive.context import (
    PLAN_FAILED,
    SKILL_FAILED,
    Context,
    Status,
    Step,
    where,
)
from robot_agent.executive.goals import (
    Achieve,
    Act,
    Assert,
    Goal,
    Guard,
    Guarded,
    Maintain,
    Outcome,
    Preserve,
    Retract,
    Test,
    Wait,
    failure,
    success,
)
from robot_agent.executive.plans import Plan
from robot_agent.executive.skills import SkillStatus
from robot_agent.executive.terms import Bindings, Fact, Var, fact, resolve, substitute

MAX_INSTANT_GOALS = 1000  # a body reaching this many instant goals in one tick loops forever
MAX_PLAN_DEPTH = 64


class ActStep(Step):
    """Runs one skill; records a ``skill_failed`` fact when it fails or times out."""

    def __init__(self, goal: Act, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.skill = goal.skill
        self.args: tuple[Hashable, ...] = tuple(resolve(a, bindings) for a in goal.args)
        self.timeout = goal.timeout
        self._call: int | None = None
        self._deadline: float | None = None

    def _update(self, ctx: Context) -> Outcome | None:
        if any(isinstance(a, Var) for a in self.args):
            return failure(f"skill {self.skill} called with unbound arguments {self.args}")
        if self._call is None:
            self._call = ctx.skills.start(self.skill, self.args, ctx.now)
            ctx.record("skill_started", self.path, self.skill, repr(self.args))
            self._deadline = None if self.timeout is None else ctx.now + self.timeout
        state = ctx.skills.poll(self._call, ctx.now)
        if state.status is SkillStatus.SUCCESS:
            self._call = None
            ctx.record("skill_succeeded", self.path, self.skill, repr(state.result))
            return success(state.result)
        if state.status is SkillStatus.FAIL:
            self._call = None
            return self._failed(ctx, state.reason)
        if self._deadline is not None and ctx.now >= self._deadline:
            ctx.skills.cancel(self._call, ctx.now)
            self._call = None
            return self._failed(ctx, f"timed out after {self.timeout:g} s")
        return None

    def deadline(self) -> float | None:
        return self._deadline if self.outcome is None else None

    def _failed(self, ctx: Context, reason: str) -> Outcome:
        ctx.record("skill_failed", self.path, self.skill, reason)
        chain, pose = where(self.path), ctx.robot_pose()
        ctx.database.add(fact(SKILL_FAILED, self.skill, self.args, reason, chain, pose, ctx.now))
        return failure(f"{self.skill} failed: {reason}")

    def interrupt(self, ctx: Context) -> None:
        if self._call is not None:
            ctx.skills.cancel(self._call, ctx.now)
            self._call = None
        self._deadline = None  # a restarted skill gets its full timeout again

    def abort(self, ctx: Context) -> None:
        self.interrupt(ctx)
        super().abort(ctx)


class TestStep(Step):
    __test__ = False  # not a pytest class

    def __init__(self, goal: Test, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.condition = goal.condition
        self.bindings = bindings

    def _update(self, ctx: Context) -> Outcome | None:
        found = ctx.database.holds(self.condition, self.bindings)
        if found is None:
            return failure(f"{substitute(self.condition, self.bindings)} does not hold")
        return success(bindings=found)


class AssertStep(Step):
    def __init__(self, goal: Assert, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.item = substitute(goal.item, bindings)

    def _update(self, ctx: Context) -> Outcome | None:
        ctx.database.add(self.item)
        return success()


class RetractStep(Step):
    def __init__(self, goal: Retract, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.pattern = substitute(goal.pattern, bindings)

    def _update(self, ctx: Context) -> Outcome | None:
        ctx.database.remove(self.pattern)
        return success()


class WaitStep(Step):
    """Sleeps until the condition holds; with a timeout ends not-ok once the time passed."""

    def __init__(self, goal: Wait, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.condition = goal.condition
        self.timeout = goal.timeout
        self.bindings = bindings
        self.deadline_at: float | None = None

    def _update(self, ctx: Context) -> Outcome | None:
        if self.deadline_at is None and self.timeout is not None:
            self.deadline_at = ctx.now + self.timeout
        if self.condition is not None:
            found = ctx.database.holds(self.condition, self.bindings)
            if found is not None:
                return success(bindings=found)
        if self.deadline_at is not None and ctx.now >= self.deadline_at:
            if self.condition is None:
                return success()
            shown = substitute(self.condition, self.bindings)
            return failure(f"timed out after {self.timeout:g} s waiting for {shown}")
        return None

    def deadline(self) -> float | None:
        return self.deadline_at if self.outcome is None else None


def _earliest(*times: float | None) -> float | None:
    found = [t for t in times if t is not None]
    return min(found) if found else None


class PlanStep(Step):
    """Runs one plan's body, then applies its effects (success) or records its failure."""

    def __init__(self, plan: Plan, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__((*path, plan.name))
        self.plan = plan
        self.bindings = bindings
        self._body = plan.body(bindings)
        self._started = False
        self._child: Step | None = None
        self._reply: Outcome | None = None

    def _update(self, ctx: Context) -> Outcome | None:
        if not self._started:
            self._started = True
            ctx.record("plan_started", self.path, self.plan.name, str(self.plan.invocation))
        for _ in range(MAX_INSTANT_GOALS):
            if self._child is not None:
                if self._child.tick(ctx) is Status.RUNNING:
                    return None
                self._reply = self._child.outcome
                if (
                    self._reply is not None
                    and self._reply.ok
                    and isinstance(self._child, TestStep | WaitStep)
                ):
                    # A test or wait binds variables for the rest of the body, as in OpenPRS.
                    self.bindings = self.bindings.merge(self._reply.bindings)
                self._child = None
            try:
                goal = self._body.send(self._reply)  # type: ignore[arg-type]  # None starts it
            except StopIteration as stop:
                ended = stop.value
                return self._finish(ctx, success() if ended is None else ended)
            except Exception as exc:  # a faulty plan fails; the executive goes on
                return self._finish(ctx, failure(f"plan {self.plan.name} raised {exc!r}"))
            if not isinstance(goal, Goal):
                self._body.close()
                return self._finish(ctx, failure(f"plan {self.plan.name} yielded {goal!r}"))
            self._child = make_step(goal, self.bindings, self.path)
        self._body.close()
        return self._finish(ctx, failure(f"plan {self.plan.name} loops without waiting"))

    def deadline(self) -> float | None:
        return None if self._child is None else self._child.deadline()

    def _finish(self, ctx: Context, outcome: Outcome) -> Outcome:
        if not isinstance(outcome, Outcome):
            outcome = failure(f"plan {self.plan.name} returned {outcome!r}")
        ctx.record(
            "plan_succeeded" if outcome.ok else "plan_failed",
            self.path,
            self.plan.name,
            outcome.reason,
        )
        if outcome.ok:
            for item in self.plan.retracts:
                ctx.database.remove(item, self.bindings)
            for item in self.plan.asserts:
                ctx.database.add(substitute(item, self.bindings))
        else:
            ctx.database.add(
                fact(PLAN_FAILED, self.plan.name, outcome.reason, where(self.path), ctx.now)
            )
        return outcome

    def interrupt(self, ctx: Context) -> None:
        if self._child is not None:
            self._child.interrupt(ctx)

    def abort(self, ctx: Context) -> None:
        if self._child is not None:
            self._child.abort(ctx)
        self._body.close()
        super().abort(ctx)


class AchieveStep(Step):
    """True at once if the goal is in the database; else tries the applicable plans in turn."""

    def __init__(self, goal: Achieve, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.goal = substitute(goal.goal, bindings)
        self._candidates: list[tuple[Plan, Bindings]] | None = None
        self._running: PlanStep | None = None
        self._reasons: list[str] = []

    def _update(self, ctx: Context) -> Outcome | None:
        if self._candidates is None:
            if not self.goal.is_ground:
                return failure(f"cannot achieve {self.goal}: unbound variables")
            if len(self.path) >= MAX_PLAN_DEPTH:
                return failure(f"cannot achieve {self.goal}: plans nest too deep")
            if ctx.database.holds(self.goal) is not None:
                return success()
            self._candidates = ctx.library.applicable(self.goal, ctx.database)
            if not self._candidates:
                why = "its context does not hold" if ctx.library.knows(self.goal) else "none"
                return failure(f"no applicable plan for {self.goal} ({why})")
        while True:
            if self._running is None:
                if not self._candidates:
                    return failure(self._reasons[-1] if self._reasons else "no plan left")
                chosen, b = self._candidates.pop(0)
                self._running = PlanStep(chosen, b, self.path)
            if self._running.tick(ctx) is Status.RUNNING:
                return None
            outcome = self._running.outcome
            assert outcome is not None
            if outcome.ok:
                return outcome
            self._reasons.append(outcome.reason)
            self._running = None

    def deadline(self) -> float | None:
        return None if self._running is None else self._running.deadline()

    def interrupt(self, ctx: Context) -> None:
        if self._running is not None:
            self._running.interrupt(ctx)

    def abort(self, ctx: Context) -> None:
        if self._running is not None:
            self._running.abort(ctx)
        super().abort(ctx)


class GuardedStep(Step):
    """A main goal with preserve and maintain guards, checked before every tick of it."""

    def __init__(self, goal: Guarded, bindings: Bindings, path: tuple[str, ...]) -> None:
        super().__init__(path)
        self.bindings = bindings
        self.guards: tuple[Guard, ...] = goal.guards
        self.main = make_step(goal.main, bindings, path)
        self.restoring: tuple[Fact, AchieveStep] | None = None
        self.interruptions = 0

    def _update(self, ctx: Context) -> Outcome | None:
        while True:
            if self.restoring is not None:
                condition, restore = self.restoring
                if restore.tick(ctx) is Status.RUNNING:
                    return None
                self.restoring = None
                assert restore.outcome is not None
                if not restore.outcome.ok:
                    self.main.abort(ctx)
                    return failure(f"could not maintain {condition}: {restore.outcome.reason}")
                if ctx.database.holds(condition) is None:
                    self.main.abort(ctx)
                    return failure(f"could not maintain {condition}: its plan did not assert it")
            violated = self._violated(ctx)
            if violated is None:
                break
            condition = substitute(violated.condition, self.bindings)
            if isinstance(violated, Preserve):
                self.main.abort(ctx)
                return failure(f"preserved condition {condition} no longer holds")
            assert isinstance(violated, Maintain)
            self.main.interrupt(ctx)
            self.interruptions += 1
            ctx.record("interrupted", self.path, str(condition), "maintained condition lost")
            self.restoring = (condition, AchieveStep(Achieve(condition), self.bindings, self.path))
        if self.main.tick(ctx) is Status.RUNNING:
            return None
        return self.main.outcome

    def deadline(self) -> float | None:
        restoring = None if self.restoring is None else self.restoring[1].deadline()
        return _earliest(restoring, self.main.deadline())

    def _violated(self, ctx: Context) -> Guard | None:
        for guard in self.guards:
            if ctx.database.holds(guard.condition, self.bindings) is None:
                return guard
        return None

    def interrupt(self, ctx: Context) -> None:
        if self.restoring is not None:
            self.restoring[1].interrupt(ctx)
        self.main.interrupt(ctx)

    def abort(self, ctx: Context) -> None:
        if self.restoring is not None:
            self.restoring[1].abort(ctx)
        self.main.abort(ctx)
        super().abort(ctx)


def make_step(goal: Goal, bindings: Bindings, path: tuple[str, ...]) -> Step:
    """The step that pursues a goal."""
    if isinstance(goal, Act):
        return ActStep(goal, bindings, path)
    if isinstance(goal, Achieve):
        return AchieveStep(goal, bindings, path)
    if isinstance(goal, Test):
        return TestStep(goal, bindings, path)
    if isinstance(goal, Wait):
        return WaitStep(goal, bindings, path)
    if isinstance(goal, Assert):
        return AssertStep(goal, bindings, path)
    if isinstance(goal, Retract):
        return RetractStep(goal, bindings, path)
    if isinstance(goal, Guarded):
        return GuardedStep(goal, bindings, path)
    raise TypeError(f"not a goal: {goal!r}")
