"""Facts, plan variables and matching: the vocabulary of the executive's database.

A fact is a predicate name with arguments, ``(robotPosition 1.0 2.0 0.0)`` in OpenPRS and
``fact("robotPosition", 1.0, 2.0, 0.0)`` here. A pattern is a fact that may hold variables
(OpenPRS ``$X``); matching a pattern against a ground fact extends a set of bindings. Variables
are typed, so that ``bindings[ZONE]`` reads back as the type the plan declared.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar, cast

T = TypeVar("T")


class Var(Generic[T]):
    """A plan variable; equal by name, so plans may share module-level variables."""

    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        self.name = name

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Var) and other.name == self.name

    def __hash__(self) -> int:
        return hash(("$", self.name))

    def __repr__(self) -> str:
        return f"${self.name}"


def variables(names: str) -> tuple[Var[Any], ...]:
    """Several untyped variables at once: ``X, Y = variables("X Y")``."""
    return tuple(Var[Any](n) for n in names.split())


@dataclass(frozen=True, slots=True)
class Fact:
    """A predicate and its arguments; a pattern when some argument is a ``Var``."""

    name: str
    args: tuple[Hashable, ...] = ()

    def __str__(self) -> str:
        if not self.args:
            return f"({self.name})"
        return "(" + " ".join([self.name, *(str(a) for a in self.args)]) + ")"

    @property
    def is_ground(self) -> bool:
        return not any(isinstance(a, Var) for a in self.args)


def fact(name: str, *args: Hashable) -> Fact:
    """``fact("gripperState", "ready")`` is the OpenPRS fact ``(gripperState ready)``."""
    return Fact(name, tuple(args))


class Bindings:
    """An immutable map from variables to values; ``extend`` returns a new one."""

    __slots__ = ("_values",)

    def __init__(self, values: dict[Var[Any], Hashable] | None = None) -> None:
        self._values: dict[Var[Any], Hashable] = dict(values or {})

    def __getitem__(self, var: Var[T]) -> T:
        try:
            return cast(T, self._values[var])
        except KeyError:
            raise KeyError(f"variable {var!r} is not bound") from None

    def get(self, var: Var[T], default: T | None = None) -> T | None:
        return cast("T | None", self._values.get(var, default))

    def __contains__(self, var: object) -> bool:
        return var in self._values

    def __iter__(self) -> Iterator[Var[Any]]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Bindings) and other._values == self._values

    def __hash__(self) -> int:
        return hash(frozenset(self._values.items()))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k!r}={v!r}" for k, v in self._values.items())
        return f"Bindings({inner})"

    def extend(self, var: Var[Any], value: Hashable) -> Bindings:
        values = dict(self._values)
        values[var] = value
        return Bindings(values)

    def merge(self, other: Bindings) -> Bindings:
        values = dict(self._values)
        values.update(other._values)
        return Bindings(values)


EMPTY = Bindings()


def resolve(term: Hashable, bindings: Bindings) -> Hashable:
    """A term with its variable replaced by its value, if bound."""
    if isinstance(term, Var) and term in bindings:
        return bindings[term]  # type: ignore[no-any-return]
    return term


def substitute(pattern: Fact, bindings: Bindings) -> Fact:
    """The pattern with every bound variable replaced by its value."""
    if not pattern.args:
        return pattern
    return Fact(pattern.name, tuple(resolve(a, bindings) for a in pattern.args))


def match_term(pattern: Hashable, value: Hashable, bindings: Bindings) -> Bindings | None:
    """Bindings extended so that ``pattern`` equals ``value``, or None if they differ."""
    pattern = resolve(pattern, bindings)
    if isinstance(pattern, Var):
        return bindings.extend(pattern, value)
    return bindings if pattern == value else None


def match(pattern: Fact, ground: Fact, bindings: Bindings) -> Bindings | None:
    """One-way match of a pattern against a ground fact."""
    if pattern.name != ground.name or len(pattern.args) != len(ground.args):
        return None
    b: Bindings | None = bindings
    for p, v in zip(pattern.args, ground.args, strict=True):
        assert b is not None
        b = match_term(p, v, b)
        if b is None:
            return None
    return b
