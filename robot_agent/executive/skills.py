"""The executive's door to the low level: start a skill with arguments, poll its status.

The executive only knows ``SkillRunner``: it starts a skill by name, polls it once per tick
until it reports SUCCESS or FAIL(reason), and cancels it when a goal is interrupted. A
``SkillTable`` is the runner the agent uses: it maps skill names to factories of ``Skill``
objects (the lifecycle of a py_trees behaviour: created with its arguments, then ``update``
every tick, ``cancel`` when stopped early), so that the asyncio shell binds real skills and a
unit test binds fakes the same way.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Protocol


class SkillStatus(enum.Enum):
    RUNNING = "RUNNING"
    SUCCESS = "SUCCESS"
    FAIL = "FAIL"


@dataclass(frozen=True, slots=True)
class SkillState:
    """A skill's status; a failed skill says why, a successful one may return a result."""

    status: SkillStatus
    reason: str = ""
    result: Hashable = None

    @staticmethod
    def running() -> SkillState:
        return _RUNNING

    @staticmethod
    def success(result: Hashable = None) -> SkillState:
        return SkillState(SkillStatus.SUCCESS, "", result)

    @staticmethod
    def fail(reason: str) -> SkillState:
        return SkillState(SkillStatus.FAIL, reason)


_RUNNING = SkillState(SkillStatus.RUNNING)


class SkillRunner(Protocol):
    """What the executive calls. ``start`` returns a call id that ``poll``/``cancel`` take."""

    def start(self, skill: str, args: tuple[Hashable, ...], now: float) -> int: ...

    def poll(self, call: int, now: float) -> SkillState: ...

    def cancel(self, call: int, now: float) -> None: ...


class Skill(Protocol):
    """One running invocation of a skill."""

    def update(self, now: float) -> SkillState: ...

    def cancel(self, now: float) -> None: ...


SkillFactory = Callable[[tuple[Hashable, ...], float], Skill]


class _Failed:
    """A skill that could not be started: it fails on its first poll."""

    def __init__(self, reason: str) -> None:
        self._reason = reason

    def update(self, now: float) -> SkillState:
        return SkillState.fail(self._reason)

    def cancel(self, now: float) -> None:
        return None


class SkillTable:
    """A ``SkillRunner`` over named skill factories."""

    def __init__(self, factories: dict[str, SkillFactory] | None = None) -> None:
        self._factories: dict[str, SkillFactory] = dict(factories or {})
        self._running: dict[int, Skill] = {}
        self._next_call = 1

    def bind(self, name: str, factory: SkillFactory) -> None:
        self._factories[name] = factory

    @property
    def names(self) -> list[str]:
        return sorted(self._factories)

    def start(self, skill: str, args: tuple[Hashable, ...], now: float) -> int:
        factory = self._factories.get(skill)
        instance: Skill
        if factory is None:
            instance = _Failed(f"no skill named {skill!r}")
        else:
            try:
                instance = factory(args, now)
            except (TypeError, ValueError) as exc:
                instance = _Failed(f"bad arguments {args!r}: {exc}")
        call = self._next_call
        self._next_call += 1
        self._running[call] = instance
        return call

    def poll(self, call: int, now: float) -> SkillState:
        instance = self._running.get(call)
        if instance is None:
            return SkillState.fail(f"no running skill call {call}")
        try:
            state = instance.update(now)
        except Exception as exc:  # a faulty skill fails its call; the executive goes on
            instance.cancel(now)
            state = SkillState.fail(f"skill raised {exc!r}")
        if state.status is not SkillStatus.RUNNING:
            del self._running[call]
        return state

    def cancel(self, call: int, now: float) -> None:
        instance = self._running.pop(call, None)
        if instance is not None:
            instance.cancel(now)

    @property
    def running_calls(self) -> int:
        return len(self._running)
