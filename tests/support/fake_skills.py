"""Fake skills at the edge of the executive's unit tests: scripted, logged, no I/O."""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field

from robot_agent.executive import SkillState, SkillTable


@dataclass
class SkillLog:
    """What the executive did to the skills, in order: ("start"|"cancel", name, args, time)."""

    events: list[tuple[str, str, tuple[Hashable, ...], float]] = field(default_factory=list)

    def starts(self, name: str | None = None) -> list[tuple[Hashable, ...]]:
        return [a for e, n, a, _ in self.events if e == "start" and (name is None or n == name)]

    def names(self) -> list[str]:
        return [f"{e} {n}" for e, n, _, _ in self.events]


class ScriptedSkill:
    """Reports RUNNING ``running`` times, then the final state."""

    def __init__(
        self, log: SkillLog, name: str, args: tuple[Hashable, ...], running: int, final: SkillState
    ) -> None:
        self._log, self._name, self._args = log, name, args
        self._left = running
        self._final = final

    def update(self, now: float) -> SkillState:
        if self._left > 0:
            self._left -= 1
            return SkillState.running()
        return self._final

    def cancel(self, now: float) -> None:
        self._log.events.append(("cancel", self._name, self._args, now))


Behaviour = Callable[[tuple[Hashable, ...], int], tuple[int, SkillState]]


class FakeSkills(SkillTable):
    """A skill table whose skills follow scripts: ``behaviour(args, attempt)`` gives the
    number of RUNNING polls and the final state of the attempt-th start (0-based)."""

    def __init__(self, behaviours: dict[str, Behaviour] | None = None) -> None:
        super().__init__()
        self.log = SkillLog()
        self._attempts: dict[str, int] = {}
        for name, behaviour in (behaviours or {}).items():
            self.script(name, behaviour)

    def script(self, name: str, behaviour: Behaviour) -> None:
        def factory(args: tuple[Hashable, ...], now: float) -> ScriptedSkill:
            attempt = self._attempts.get(name, 0)
            self._attempts[name] = attempt + 1
            self.log.events.append(("start", name, args, now))
            running, final = behaviour(args, attempt)
            return ScriptedSkill(self.log, name, args, running, final)

        self.bind(name, factory)


def succeeds(running: int = 0, result: Hashable = None) -> Behaviour:
    return lambda _args, _attempt: (running, SkillState.success(result))


def fails(reason: str, running: int = 0) -> Behaviour:
    return lambda _args, _attempt: (running, SkillState.fail(reason))


def fails_then_succeeds(
    failures: int, result: Hashable = None, reason: str = "blocked"
) -> Behaviour:
    def behaviour(_args: tuple[Hashable, ...], attempt: int) -> tuple[int, SkillState]:
        if attempt < failures:
            return 0, SkillState.fail(reason)
        return 0, SkillState.success(result)

    return behaviour


def by_args(table: dict[tuple[Hashable, ...], SkillState], default: SkillState) -> Behaviour:
    return lambda args, _attempt: (0, table.get(args, default))


def statuses(values: Iterable[object]) -> list[str]:
    return [getattr(v, "name", str(v)) for v in values]
