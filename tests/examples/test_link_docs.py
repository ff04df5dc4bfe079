"""docs/team-link.md and docs/robot-link.md stand alone: they point at nothing outside the
repository, name every message, field and enum value of the team and robot links' protos, and
their tag table and tag-to-centre offset are the simulator's; the example written from them
imports nothing of the project but `wireformat`."""

from __future__ import annotations

import ast
import importlib
import math
import pkgutil
import re
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from google.protobuf.descriptor import Descriptor

from field_model import Pose2D, normalize_angle, tag_ids, tag_pose

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "docs" / "team-link.md", ROOT / "docs" / "robot-link.md"]
TEXT = "\n".join(p.read_text() for p in DOCS)
PACKAGES = ["wireformat.msgs.rcll_team", "wireformat.msgs.rcll_sim"]
#: repository paths the docs may name in backticks (checked to exist)
_REPO_PATH = re.compile(r"`((?:docs|protos|examples|tests|wireformat)/[^`\s]*)`")


def _walk(d: Descriptor) -> Iterator[Descriptor]:
    yield d
    for nested in d.nested_types:
        yield from _walk(nested)


def _proto_names() -> list[str]:
    names = []
    for package in PACKAGES:
        for info in pkgutil.iter_modules(importlib.import_module(package).__path__):
            if not info.name.endswith("_pb2"):
                continue
            file = importlib.import_module(f"{package}.{info.name}").DESCRIPTOR
            for message in file.message_types_by_name.values():
                for d in _walk(message):
                    names.append(d.name)
                    names += [f"{d.name}.{f.name}" for f in d.fields]
                    enums = [v.name for e in d.enum_types if e.name != "CompType" for v in e.values]
                    names += [f"{d.name}.{v}" for v in enums]
            names += [v.name for e in file.enum_types_by_name.values() for v in e.values]
    return names


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_the_docs_point_at_nothing_outside_the_repository(doc: Path) -> None:
    text = doc.read_text()
    assert "../" not in text and "shared/" not in text
    for target in re.findall(r"\]\(([^)]*)\)", text):  # markdown links: files of the repo only
        assert not re.match(r"[a-z]+:", target), target
        assert (doc.parent / target.split("#")[0]).exists(), target
    named = _REPO_PATH.findall(text)
    assert named, "the docs name the protos and the example"
    for path in named:
        assert (ROOT / path.rstrip(".,")).exists() or list(ROOT.glob(path)), path


def test_the_docs_name_every_message_field_and_enum_value_of_the_link_protos() -> None:
    missing = []
    for name in _proto_names():
        word = name.rsplit(".", 1)[-1]
        if not re.search(rf"\b{re.escape(word)}\b", TEXT):
            missing.append(name)
    assert missing == []


def test_the_tag_table_and_offset_are_the_simulators() -> None:
    rows = re.findall(r"\| ([CM]-[A-Z]{2}\d?) \| (\d+) \| (\d+) \|", TEXT)
    assert len(rows) == 12
    assert {name: (int(i), int(o)) for name, i, o in rows} == {n: tag_ids(n) for n, _, _ in rows}
    offset = float(re.findall(r"(\d\.\d+) m from the centre", TEXT)[0])
    for yaw in (0.0, 0.7, -2.4):  # the doc's formula from a marker back to the machine pose
        machine = Pose2D(1.3, 4.2, yaw)
        for output in (False, True):
            t = tag_pose(machine, output)
            x, y = t.x - offset * math.cos(t.yaw), t.y - offset * math.sin(t.yaw)
            back = t.yaw - math.pi if output else t.yaw
            assert (x, y) == pytest.approx((machine.x, machine.y), abs=1e-9)
            assert normalize_angle(back - machine.yaw) == pytest.approx(0.0, abs=1e-9)


def test_the_example_uses_wireformat_and_the_standard_library_only() -> None:
    source = ROOT / "examples" / "team_robot.py"  # written from the two docs only
    tops = set()
    for node in ast.walk(ast.parse(source.read_text())):
        if isinstance(node, ast.Import):
            tops |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            tops.add(node.module.split(".")[0])
    assert tops - set(sys.stdlib_module_names) == {"wireformat"}
