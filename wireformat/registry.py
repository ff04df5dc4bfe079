"""The (COMP_ID, MSG_TYPE) -> message type registry (wire-spec section 2.3).

A message type can be framed on its own only if it declares a nested enum ``CompType`` with the
values ``COMP_ID`` and ``MSG_TYPE``; those two numbers go into the message header. The registry
is filled from generated modules, the way the referee box fills its own from a folder of .proto
files.
"""

from __future__ import annotations

import functools
import importlib
import pkgutil
from collections.abc import Iterable, Iterator, Mapping
from types import ModuleType
from typing import TYPE_CHECKING, Any, cast

from google.protobuf.descriptor import Descriptor
from google.protobuf.message import DecodeError, EncodeError, Message

from wireformat.errors import (
    InvalidString,
    MessageParseError,
    MissingRequiredFields,
    NotRoutable,
    UnknownMessageType,
    UsageError,
)
from wireformat.validation import invalid_string_field

MessageKey = tuple[int, int]
if TYPE_CHECKING:
    from google._upb import _message as _upb_message

    # Generated classes carry either the pure-Python or the upb descriptor type.
    AnyDescriptor = Descriptor | _upb_message.Descriptor


def missing_fields(message: Message) -> str:
    """Comma-separated paths of the required fields a message lacks."""
    errors: list[str] = cast(Any, message).FindInitializationErrors()
    return ", ".join(errors)


def comp_type_of(descriptor: AnyDescriptor) -> MessageKey | None:
    """(COMP_ID, MSG_TYPE) declared by a message's nested CompType enum, or None."""
    enum = descriptor.enum_types_by_name.get("CompType")
    if enum is None:
        return None
    values = enum.values_by_name
    if "COMP_ID" not in values or "MSG_TYPE" not in values:
        return None
    comp_id, msg_type = values["COMP_ID"].number, values["MSG_TYPE"].number
    if not (0 <= comp_id <= 0xFFFF and 0 <= msg_type <= 0xFFFF):
        raise UsageError(f"{descriptor.full_name}: CompType values must fit 16 bits")
    return comp_id, msg_type


class MessageRegistry:
    """Knows every message type that may travel as a frame, by key and by full name."""

    def __init__(self, classes: Iterable[type[Message]] = ()) -> None:
        self._by_key: dict[MessageKey, type[Message]] = {}
        self._by_name: dict[str, type[Message]] = {}
        self._key_by_name: dict[str, MessageKey] = {}
        self._key_by_class: dict[type[Message], MessageKey] = {}
        for cls in classes:
            self.register(cls)

    def register(self, cls: type[Message]) -> MessageKey:
        """Add one message class; it must carry a CompType enum."""
        descriptor = cls.DESCRIPTOR
        key = comp_type_of(descriptor)
        if key is None:
            raise NotRoutable(f"{descriptor.full_name} has no CompType enum")
        other = self._by_key.get(key)
        if other is not None and other.DESCRIPTOR.full_name != descriptor.full_name:
            raise UsageError(
                f"{key[0]}:{key[1]} is claimed by {other.DESCRIPTOR.full_name} "
                f"and {descriptor.full_name}"
            )
        self._by_key[key] = cls
        self._by_name[descriptor.full_name] = cls
        self._key_by_name[descriptor.full_name] = key
        self._key_by_class[cls] = key
        return key

    def register_module(self, module: ModuleType) -> None:
        """Add every top-level message of a generated ``*_pb2`` module that carries CompType."""
        for name in module.DESCRIPTOR.message_types_by_name:
            cls = getattr(module, name)
            if comp_type_of(cls.DESCRIPTOR) is not None:
                self.register(cls)

    @property
    def classes_by_key(self) -> Mapping[MessageKey, type[Message]]:
        """The registry as a mapping, for hot paths that look classes up directly (do not
        modify it: use :meth:`register`)."""
        return self._by_key

    @property
    def keys_by_class(self) -> Mapping[type[Message], MessageKey]:
        return self._key_by_class

    def __contains__(self, key: object) -> bool:
        return key in self._by_key

    def __iter__(self) -> Iterator[MessageKey]:
        return iter(sorted(self._by_key))

    def __len__(self) -> int:
        return len(self._by_key)

    def message_class(self, key: MessageKey) -> type[Message]:
        try:
            return self._by_key[key]
        except KeyError:
            raise UnknownMessageType(*key) from None

    def by_name(self, full_name: str) -> type[Message]:
        """The class of a registered type by full name (``llsf_msgs.BeaconSignal``)."""
        try:
            return self._by_name[full_name]
        except KeyError:
            close = [n for n in self._by_name if n.endswith("." + full_name)]
            if len(close) == 1:
                return self._by_name[close[0]]
            raise UsageError(f"unknown message type {full_name!r}") from None

    def key_of(self, message: Message) -> MessageKey:
        """(COMP_ID, MSG_TYPE) for a message to be sent."""
        full_name = message.DESCRIPTOR.full_name
        key = self._key_by_name.get(full_name)
        if key is None:
            key = comp_type_of(message.DESCRIPTOR)
            if key is None:
                raise NotRoutable(f"{full_name} has no CompType enum and cannot be sent alone")
        return key

    def serialize(self, message: Message) -> tuple[MessageKey, bytes]:
        """Key and protobuf bytes of a message; refuses one that lacks required fields."""
        key = self._key_by_class.get(type(message))
        if key is None:
            key = self.key_of(message)
        try:
            # SerializeToString checks required fields itself (in C), so no IsInitialized here.
            return key, message.SerializeToString()
        except EncodeError:
            raise MissingRequiredFields(
                f"{message.DESCRIPTOR.full_name} lacks required fields: {missing_fields(message)}"
            ) from None

    def parse(self, comp_id: int, msg_type: int, payload: bytes) -> Message:
        """Parse protobuf bytes as the registered type; enforce required fields like C++ peers
        and valid UTF-8 in string fields (see :mod:`wireformat.validation`)."""
        cls = self._by_key.get((comp_id, msg_type))
        if cls is None:
            raise UnknownMessageType(comp_id, msg_type)
        message = cls()
        try:
            message.ParseFromString(payload)
        except (DecodeError, ValueError, RecursionError) as exc:
            raise MessageParseError(comp_id, msg_type, f"failed to parse: {exc}") from None
        if not message.IsInitialized():
            raise MessageParseError(
                comp_id, msg_type, f"missing required fields: {missing_fields(message)}"
            )
        bad = invalid_string_field(message)
        if bad is not None:
            raise InvalidString(comp_id, msg_type, f"string field {bad} is not valid UTF-8")
        return message


def generated_modules() -> list[ModuleType]:
    """Every generated ``*_pb2`` module under :mod:`wireformat.msgs`."""
    import wireformat.msgs as msgs

    modules: list[ModuleType] = []
    for pkg in pkgutil.iter_modules(msgs.__path__):
        if not pkg.ispkg:
            continue
        package = importlib.import_module(f"wireformat.msgs.{pkg.name}")
        for mod in pkgutil.iter_modules(package.__path__):
            if mod.name.endswith("_pb2"):
                modules.append(importlib.import_module(f"{package.__name__}.{mod.name}"))
    return modules


@functools.cache
def default_registry() -> MessageRegistry:
    """A registry of every message the project knows: llsf_msgs and the project's own packages."""
    registry = MessageRegistry()
    for module in generated_modules():
        registry.register_module(module)
    return registry
