"""The fact database: the agent's belief (OpenPRS kernel, section 5.3.2).

Ground facts are stored; evaluable predicates and evaluable functions (section 5.3.3) are
computed when a goal asks for them, so that knowledge held by the low level (seen machines,
the zone of a way-point) needs no copying into the database.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterator

from robot_agent.executive.terms import EMPTY, Bindings, Fact, match, match_term, substitute

EvaluablePredicate = Callable[..., bool]
EvaluableFunction = Callable[..., Hashable | None]


class DatabaseError(ValueError):
    """A fact cannot be stored or evaluated (the caller misused the database)."""


class FactDatabase:
    """Ground facts in insertion order, plus evaluable predicates and functions.

    An evaluable predicate ``name`` is called with the pattern's (ground) arguments and holds
    when it returns True. An evaluable function ``name`` is called with all arguments but the
    last; its value is matched against the last one, so ``fact("zoneOf", WP, ZONE)`` binds ZONE.
    """

    def __init__(self) -> None:
        self._facts: dict[str, dict[Fact, None]] = {}
        self._predicates: dict[str, EvaluablePredicate] = {}
        self._functions: dict[str, EvaluableFunction] = {}
        self.version = 0  # counts changes; a waiting goal need not re-check an unchanged database

    def define_predicate(self, name: str, predicate: EvaluablePredicate) -> None:
        self._predicates[name] = predicate

    def define_function(self, name: str, function: EvaluableFunction) -> None:
        self._functions[name] = function

    def add(self, item: Fact) -> bool:
        """Store a ground fact; True if it was new."""
        if not item.is_ground:
            raise DatabaseError(f"cannot assert {item}: it holds unbound variables")
        if item.name in self._predicates or item.name in self._functions:
            raise DatabaseError(f"cannot assert {item}: {item.name} is evaluated, not stored")
        bucket = self._facts.setdefault(item.name, {})
        if item in bucket:
            return False
        bucket[item] = None
        self.version += 1
        return True

    def remove(self, pattern: Fact, bindings: Bindings = EMPTY) -> int:
        """Retract every stored fact matching the pattern; the number retracted."""
        bucket = self._facts.get(pattern.name)
        if not bucket:
            return 0
        pattern = substitute(pattern, bindings)
        gone = [f for f in bucket if match(pattern, f, EMPTY) is not None]
        for f in gone:
            del bucket[f]
        if gone:
            self.version += 1
        return len(gone)

    def query(self, pattern: Fact, bindings: Bindings = EMPTY) -> Iterator[Bindings]:
        """Every extension of the bindings under which the pattern holds."""
        ground = substitute(pattern, bindings)
        predicate = self._predicates.get(pattern.name)
        if predicate is not None:
            if not ground.is_ground:
                raise DatabaseError(f"evaluable predicate {ground} needs ground arguments")
            if predicate(*ground.args):
                yield bindings
            return
        function = self._functions.get(pattern.name)
        if function is not None:
            *inputs, output = ground.args or (None,)
            if not Fact(ground.name, tuple(inputs)).is_ground:
                raise DatabaseError(f"evaluable function {ground} needs ground inputs")
            value = function(*inputs)
            if value is not None:
                b = match_term(output, value, bindings)
                if b is not None:
                    yield b
            return
        for stored in list(self._facts.get(pattern.name, ())):
            b = match(ground, stored, bindings)
            if b is not None:
                yield b

    def holds(self, pattern: Fact, bindings: Bindings = EMPTY) -> Bindings | None:
        """The first extension under which the pattern holds, or None."""
        return next(self.query(pattern, bindings), None)

    def facts(self, name: str | None = None) -> list[Fact]:
        """The stored facts, of one predicate or all."""
        if name is not None:
            return list(self._facts.get(name, ()))
        return [f for bucket in self._facts.values() for f in bucket]
