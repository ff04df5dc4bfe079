"""The .proto files in protos/ produce exactly the descriptors of refbox tag 2016-1."""

from __future__ import annotations

import json
from typing import Any

import pytest
from google.protobuf import descriptor_pb2
from google.protobuf.descriptor import Descriptor, EnumDescriptor

from tests.conftest import SPEC
from wireformat.registry import comp_type_of, default_registry, generated_modules

SCHEMA = json.loads((SPEC / "schema-2016-1.json").read_text())
PACKAGES = {"llsf_msgs", "llsf_log_msgs"}

_T = descriptor_pb2.FieldDescriptorProto
_SCALAR = {
    _T.TYPE_DOUBLE: ("double", 1),
    _T.TYPE_FLOAT: ("float", 5),
    _T.TYPE_INT64: ("int64", 0),
    _T.TYPE_UINT64: ("uint64", 0),
    _T.TYPE_INT32: ("int32", 0),
    _T.TYPE_FIXED64: ("fixed64", 1),
    _T.TYPE_FIXED32: ("fixed32", 5),
    _T.TYPE_BOOL: ("bool", 0),
    _T.TYPE_STRING: ("string", 2),
    _T.TYPE_BYTES: ("bytes", 2),
    _T.TYPE_UINT32: ("uint32", 0),
    _T.TYPE_SFIXED32: ("sfixed32", 5),
    _T.TYPE_SFIXED64: ("sfixed64", 1),
    _T.TYPE_SINT32: ("sint32", 0),
    _T.TYPE_SINT64: ("sint64", 0),
}
_LABEL = {
    _T.LABEL_OPTIONAL: "optional",
    _T.LABEL_REQUIRED: "required",
    _T.LABEL_REPEATED: "repeated",
}


def _file_protos() -> dict[str, descriptor_pb2.FileDescriptorProto]:
    protos = {}
    for module in generated_modules():
        fd = module.DESCRIPTOR
        if fd.package in PACKAGES:
            proto = descriptor_pb2.FileDescriptorProto()
            fd.CopyToProto(proto)
            protos[fd.name] = proto
    return protos


def _field_row(f: descriptor_pb2.FieldDescriptorProto) -> dict[str, Any]:
    """A field as the schema file records it, taken from the compiled descriptor."""
    if f.type == _T.TYPE_MESSAGE:
        type_name, kind, wire = f.type_name.lstrip("."), "message", 2
    elif f.type == _T.TYPE_ENUM:
        type_name, kind, wire = f.type_name.lstrip("."), "enum", 0
    else:
        (type_name, wire), kind = _SCALAR[f.type], "scalar"
    return {
        "number": f.number,
        "name": f.name,
        "label": _LABEL[f.label],
        "type": type_name,
        "kind": kind,
        "wire_type": wire,
        "default": f.default_value if f.HasField("default_value") else None,
    }


def _all_messages() -> dict[str, Descriptor]:
    found: dict[str, Descriptor] = {}

    def walk(d: Descriptor) -> None:
        found[d.full_name] = d
        for nested in d.nested_types:
            walk(nested)

    for module in generated_modules():
        if module.DESCRIPTOR.package in PACKAGES:
            for d in module.DESCRIPTOR.message_types_by_name.values():
                walk(d)
    return found


def _all_enums() -> dict[str, EnumDescriptor]:
    found: dict[str, EnumDescriptor] = {}
    for module in generated_modules():
        if module.DESCRIPTOR.package in PACKAGES:
            for e in module.DESCRIPTOR.enum_types_by_name.values():
                found[e.full_name] = e
    for d in _all_messages().values():
        for e in d.enum_types:
            found[e.full_name] = e
    return found


def test_same_files_packages_imports_and_options() -> None:
    protos = _file_protos()
    assert sorted(protos) == sorted(f["file"] for f in SCHEMA["files"])
    for expected in SCHEMA["files"]:
        proto = protos[expected["file"]]
        assert proto.package == expected["package"], expected["file"]
        assert list(proto.dependency) == expected["imports"], expected["file"]
        assert proto.syntax in ("", "proto2"), expected["file"]
        java_package = (
            proto.options.java_package if proto.options.HasField("java_package") else None
        )
        outer = (
            proto.options.java_outer_classname
            if proto.options.HasField("java_outer_classname")
            else None
        )
        assert java_package == expected["java_package"], expected["file"]
        assert outer == expected["java_outer_classname"], expected["file"]


def test_same_messages_and_fields() -> None:
    messages = _all_messages()
    assert sorted(messages) == sorted(m["full_name"] for m in SCHEMA["messages"])
    differences = []
    for expected in SCHEMA["messages"]:
        d = messages[expected["full_name"]]
        proto = descriptor_pb2.DescriptorProto()
        d.CopyToProto(proto)
        if d.file.name != expected["file"]:
            differences.append((expected["full_name"], "file", d.file.name))
        key = comp_type_of(d)
        if (key or (None, None)) != (expected["comp_id"], expected["msg_type"]):
            differences.append((expected["full_name"], "comp_type", key))
        actual_fields = sorted((_field_row(f) for f in proto.field), key=lambda r: r["number"])
        expected_fields = sorted(expected["fields"], key=lambda row: row["number"])
        if actual_fields != expected_fields:
            differences.append((expected["full_name"], "fields", actual_fields, expected_fields))
        nested = sorted(n.full_name for n in d.nested_types)
        if nested != sorted(expected["nested_messages"]):
            differences.append((expected["full_name"], "nested", nested))
    assert differences == []


def test_same_enums_and_values() -> None:
    enums = _all_enums()
    assert sorted(enums) == sorted(e["full_name"] for e in SCHEMA["enums"])
    for expected in SCHEMA["enums"]:
        e = enums[expected["full_name"]]
        assert e.file.name == expected["file"], expected["full_name"]
        values = [{"name": v.name, "number": v.number} for v in e.values]
        assert values == expected["values"], expected["full_name"]


def test_registry_routing_equals_schema_routing() -> None:
    registry = default_registry()
    expected = {(r["comp_id"], r["msg_type"]): r["message"] for r in SCHEMA["routing"]}
    actual = {
        key: registry.message_class(key).DESCRIPTOR.full_name
        for key in registry
        if registry.message_class(key).DESCRIPTOR.file.package in PACKAGES
    }
    assert actual == expected
    assert SCHEMA["duplicate_routing_keys"] == []


@pytest.mark.parametrize("name", ["llsf_msgs.Time", "llsf_msgs.Pose2D", "llsf_msgs.Ring"])
def test_nested_only_types_have_no_comp_type(name: str) -> None:
    assert comp_type_of(_all_messages()[name]) is None
