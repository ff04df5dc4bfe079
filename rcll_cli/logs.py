"""Structured logging for every process: key-value lines on the console, JSON lines to a file."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable, MutableMapping
from pathlib import Path
from typing import Any, TextIO, TypeVar

import click
import structlog

F = TypeVar("F", bound=Callable[..., Any])


def log_options(command: F) -> F:
    """The ``--log-level`` and ``--log-file`` options of every process command."""
    command = click.option(
        "--log-file",
        type=click.Path(dir_okay=False, path_type=Path),
        help="Also write structured JSON log lines to this file.",
    )(command)
    return click.option(
        "--log-level",
        default="info",
        show_default=True,
        type=click.Choice(["debug", "info", "warning", "error"]),
    )(command)


def configure_logging(level: str = "info", log_file: Path | None = None) -> None:
    """Console: readable key=value lines on stderr; file: one JSON object per line."""
    numeric = logging.getLevelName(level.upper())
    if not isinstance(numeric, int):
        raise ValueError(f"unknown log level {level!r}")
    handlers: list[tuple[TextIO, Any]] = [(sys.stderr, structlog.dev.ConsoleRenderer(colors=False))]
    if log_file is not None:
        log_file.parent.mkdir(parents=True, exist_ok=True)
        handlers.append((log_file.open("a", encoding="utf-8"), structlog.processors.JSONRenderer()))

    def fan_out(_logger: Any, _name: str, event: MutableMapping[str, Any]) -> str:
        for stream, render in handlers:
            stream.write(render(_logger, _name, dict(event)) + "\n")
            stream.flush()
        raise structlog.DropEvent

    _route_stdlib_logging(numeric)
    structlog.configure(
        processors=[
            structlog.contextvars.merge_contextvars,
            structlog.processors.add_log_level,
            structlog.processors.TimeStamper(fmt="iso", utc=True),
            fan_out,
        ],
        wrapper_class=structlog.make_filtering_bound_logger(numeric),
        cache_logger_on_first_use=True,
    )


class _ToStructlog(logging.Handler):
    """Sends the standard library's log records (the wire transports log through it) to the
    same structured console and JSON file as everything else, with their timestamps."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            event = getattr(record, "rcll_event", None) or record.getMessage()
            fields: dict[str, Any] = dict(getattr(record, "rcll_fields", None) or {})
            if record.exc_info:
                fields["exception"] = logging.Formatter().formatException(record.exc_info)
            structlog.get_logger(record.name).log(record.levelno, event, **fields)
        except Exception:  # never let logging stop the program
            self.handleError(record)


def _route_stdlib_logging(level: int) -> None:
    root = logging.getLogger()
    for handler in list(root.handlers):
        if isinstance(handler, _ToStructlog):
            root.removeHandler(handler)
    root.addHandler(_ToStructlog(level))
    root.setLevel(level)
