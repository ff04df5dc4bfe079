"""Checks on received messages that Python protobuf does not make itself.

The C++ peers reject a message that lacks required fields (Python protobuf parses it anyway:
the registry checks ``IsInitialized``). A proto2 ``string`` field holding bytes that are not
UTF-8 is another such case: upb parses it and hands the raw ``bytes`` back where every user
expects ``str``, and the first attempt to copy it into another message raises
``UnicodeDecodeError`` far from where it came in. :func:`invalid_string_field` finds such a
field once, where the message enters, so that it is dropped as the peer's protocol error.

The walk is planned once per message type: only string fields and message fields that can
(transitively) hold a string are visited, so a type without strings costs one dict lookup.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

#: Returns the dotted path of the first string field with invalid UTF-8, or None.
Checker = Callable[[Message], str | None]

_CHECKERS: dict[str, Checker | None] = {}
_PLANNING: set[str] = set()


_BY_CLASS: dict[type[Message], Checker | None] = {}


def invalid_string_field(message: Message) -> str | None:
    """The path of the first string field whose bytes are not valid UTF-8, else None."""
    cls = type(message)
    try:
        checker = _BY_CLASS[cls]
    except KeyError:
        checker = _BY_CLASS[cls] = checker_for(message.DESCRIPTOR)
    return None if checker is None else checker(message)


def checker_for(descriptor: Any) -> Checker | None:
    """The planned check of one message type (None: the type cannot hold a string)."""
    name = descriptor.full_name
    if name not in _CHECKERS:
        _PLANNING.add(name)
        try:
            _CHECKERS[name] = _plan(descriptor)
        finally:
            _PLANNING.discard(name)
    return _CHECKERS[name]


def _plan(descriptor: Any) -> Checker | None:
    strings: list[tuple[str, bool]] = []
    nested: list[tuple[str, bool, str]] = []  # field, repeated, the field's message type
    for field in descriptor.fields:
        repeated = _is_repeated(field)
        if field.type == FieldDescriptor.TYPE_STRING:
            strings.append((field.name, repeated))
        elif field.type in (FieldDescriptor.TYPE_MESSAGE, FieldDescriptor.TYPE_GROUP):
            sub = field.message_type.full_name
            # A type still being planned (a recursive one) is looked up when checking.
            if sub in _PLANNING or checker_for(field.message_type) is not None:
                nested.append((field.name, repeated, sub))
    if not strings and not nested:
        return None

    singular = tuple(name for name, repeated in strings if not repeated)
    lists = tuple(name for name, repeated in strings if repeated)

    def check(message: Message) -> str | None:
        for name in singular:
            if type(getattr(message, name)) is not str:
                return name
        for name in lists:
            for index, item in enumerate(getattr(message, name)):
                if type(item) is not str:
                    return f"{name}[{index}]"
        for name, repeated, sub_name in nested:
            sub = _CHECKERS.get(sub_name)
            if sub is None:
                continue
            if repeated:
                for index, item in enumerate(getattr(message, name)):
                    path = sub(item)
                    if path is not None:
                        return f"{name}[{index}].{path}"
            elif message.HasField(name):
                path = sub(getattr(message, name))
                if path is not None:
                    return f"{name}.{path}"
        return None

    return check


def _is_repeated(field: Any) -> bool:
    # protobuf 5+ has is_repeated; older runtimes only the label.
    is_repeated = getattr(field, "is_repeated", None)
    if is_repeated is not None:
        return bool(is_repeated)
    return bool(field.label == FieldDescriptor.LABEL_REPEATED)
