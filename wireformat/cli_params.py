"""Command-line value types shared by the project's commands (click parameter types).

``ENDPOINT``: ``HOST:PORT`` (IPv6 in brackets, ``[::1]:4444``; an empty host is loopback), given
as a ``(host, port)`` tuple. ``TEAM_KEY``: ``TEAM=KEY``, a team channel key, as ``(team, key)``.
"""

from __future__ import annotations

import click


def parse_endpoint(text: str, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """``HOST:PORT`` -> ``(host, port)``; ValueError if it is not one."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"wants HOST:PORT, got {text!r}")
    return host.strip("[]") or default_host, int(port)


def parse_team_key(text: str) -> tuple[str, str]:
    """``TEAM=KEY`` -> ``(team, key)``; ValueError if it is not one."""
    name, sep, key = text.partition("=")
    if not sep or not name:
        raise ValueError(f"wants TEAM=KEY, got {text!r}")
    return name, key


class EndpointParam(click.ParamType[tuple[str, int]]):
    """``HOST:PORT`` -> ``(host, port)``."""

    name = "HOST:PORT"

    def __init__(self, default_host: str = "127.0.0.1") -> None:
        self.default_host = default_host

    def convert(
        self, value: object, param: click.Parameter | None, ctx: click.Context | None
    ) -> tuple[str, int]:
        if isinstance(value, tuple):
            return value  # already converted (a default)
        try:
            return parse_endpoint(str(value), self.default_host)
        except ValueError as error:
            self.fail(str(error), param, ctx)


class TeamKeyParam(click.ParamType[tuple[str, str]]):
    """``TEAM=KEY`` -> ``(team, key)``."""

    name = "TEAM=KEY"

    def convert(
        self, value: object, param: click.Parameter | None, ctx: click.Context | None
    ) -> tuple[str, str]:
        if isinstance(value, tuple):
            return value
        try:
            return parse_team_key(str(value))
        except ValueError as error:
            self.fail(str(error), param, ctx)


ENDPOINT = EndpointParam()
TEAM_KEY = TeamKeyParam()
