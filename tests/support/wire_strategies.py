"""Hypothesis strategies for arbitrary messages of any registered type, built from descriptors."""

from __future__ import annotations

import functools
from typing import Any

from google.protobuf import descriptor_pb2
from google.protobuf.message import Message
from hypothesis import strategies as st

from wireformat.registry import MessageRegistry, default_registry

_T = descriptor_pb2.FieldDescriptorProto
_INT = {
    _T.TYPE_INT32: (-(2**31), 2**31 - 1),
    _T.TYPE_SINT32: (-(2**31), 2**31 - 1),
    _T.TYPE_SFIXED32: (-(2**31), 2**31 - 1),
    _T.TYPE_UINT32: (0, 2**32 - 1),
    _T.TYPE_FIXED32: (0, 2**32 - 1),
    _T.TYPE_INT64: (-(2**63), 2**63 - 1),
    _T.TYPE_SINT64: (-(2**63), 2**63 - 1),
    _T.TYPE_SFIXED64: (-(2**63), 2**63 - 1),
    _T.TYPE_UINT64: (0, 2**64 - 1),
    _T.TYPE_FIXED64: (0, 2**64 - 1),
}


@functools.cache
def _proto_of(cls: type[Message]) -> descriptor_pb2.DescriptorProto:
    proto = descriptor_pb2.DescriptorProto()
    cls.DESCRIPTOR.CopyToProto(proto)
    return proto


def _scalar(
    field: descriptor_pb2.FieldDescriptorProto, cls: type[Message]
) -> st.SearchStrategy[Any]:
    if field.type in _INT:
        low, high = _INT[field.type]
        return st.integers(low, high)
    if field.type == _T.TYPE_BOOL:
        return st.booleans()
    if field.type == _T.TYPE_FLOAT:
        return st.floats(width=32, allow_nan=False)
    if field.type == _T.TYPE_DOUBLE:
        return st.floats(allow_nan=False)
    if field.type == _T.TYPE_STRING:
        return st.text(max_size=24)
    if field.type == _T.TYPE_BYTES:
        return st.binary(max_size=24)
    if field.type == _T.TYPE_ENUM:
        enum = cls.DESCRIPTOR.fields_by_name[field.name].enum_type
        return st.sampled_from([v.number for v in enum.values])
    raise AssertionError(f"unhandled field type {field.type}")


@st.composite
def _message(draw: st.DrawFn, cls: type[Message], depth: int = 0) -> Message:
    message = cls()
    for field in _proto_of(cls).field:
        sub = cls.DESCRIPTOR.fields_by_name[field.name]
        is_message = field.type == _T.TYPE_MESSAGE
        sub_cls: Any = sub.message_type._concrete_class if is_message else None
        if field.label == _T.LABEL_REPEATED:
            count = draw(st.integers(0, 0 if depth > 2 else 3))
            container = getattr(message, field.name)
            for _ in range(count):
                if is_message:
                    container.add().CopyFrom(draw(_message(sub_cls, depth + 1)))
                else:
                    container.append(draw(_scalar(field, cls)))
            continue
        if field.label == _T.LABEL_OPTIONAL and not draw(st.booleans()):
            continue
        if is_message:
            getattr(message, field.name).CopyFrom(draw(_message(sub_cls, depth + 1)))
        else:
            setattr(message, field.name, draw(_scalar(field, cls)))
    return message


def any_message(registry: MessageRegistry | None = None) -> st.SearchStrategy[Message]:
    """Any complete (all required fields set) message of any type in the registry."""
    registry = registry or default_registry()
    classes = [registry.message_class(key) for key in registry]
    return st.sampled_from(classes).flatmap(_message)
