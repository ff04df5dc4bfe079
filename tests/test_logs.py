"""Every process's log: key-value lines on stderr and JSON lines in the file, standard-library
records (the wire transports log through ``logging``) included, with their timestamps."""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator
from pathlib import Path

import pytest
import structlog

from rcll_cli.logs import configure_logging
from wireformat.errors import TruncatedFrame
from wireformat.transport.common import log_protocol_error


@pytest.fixture
def restore_logging() -> Iterator[None]:
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    try:
        yield
    finally:
        root.handlers[:] = handlers
        root.setLevel(level)
        structlog.reset_defaults()


def test_stdlib_warnings_reach_the_json_log_with_fields(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], restore_logging: None
) -> None:
    log_file = tmp_path / "p.jsonl"
    configure_logging("info", log_file)
    log_protocol_error(TruncatedFrame("too short"), ("127.0.0.9", 4711))
    logging.getLogger("wireformat.transport").info("plain %s", "message")
    lines = [json.loads(line) for line in log_file.read_text().splitlines()]
    first = lines[0]
    assert first["event"] == "dropped frame"
    assert first["peer"] == "127.0.0.9:4711" and first["kind"] == "TruncatedFrame"
    assert first["level"] == "warning" and "timestamp" in first
    assert lines[1]["event"] == "plain message"
    err = capsys.readouterr().err
    assert "dropped frame" in err and "peer=127.0.0.9:4711" in err


def test_configuring_twice_does_not_duplicate_lines(tmp_path: Path, restore_logging: None) -> None:
    log_file = tmp_path / "p.jsonl"
    configure_logging("info", log_file)
    configure_logging("info", log_file)
    logging.getLogger("x").warning("once")
    assert sum("once" in line for line in log_file.read_text().splitlines()) == 1
