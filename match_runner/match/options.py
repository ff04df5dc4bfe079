"""Command-line options that mean the same in each command that starts a match's processes
(``rcll sim``, ``rcll match``, ``rcll drill``, ``rcll sweep``): one definition each, applied as
a decorator (each use makes its own ``click.Option``)."""

from __future__ import annotations

import click

#: every port of the environment shifted (``Ports.offset``)
PORT_BASE = click.option(
    "--port-base",
    type=int,
    default=4440,
    show_default=True,
    help="Shift every port (4440: refbox 4444, 4441-4447; simulator 4450; teamservers 4460/4461).",
)
PROCESSING_TIME_SCALE = click.option(
    "--processing-time-scale",
    type=float,
    default=1.0,
    show_default=True,
    help="Scale the stations' processing times.",
)
REFBOX_BEHAVIOUR = click.option(
    "--refbox-behaviour",
    type=click.Choice(["emulator", "real-2016-1"]),
    default="emulator",
    show_default=True,
    help="How the emulator behaves: its own timing, or as the real refbox of tag 2016-1 where "
    "a team can tell (rule cycles of 40 ms wall time with the message re-fire, GameState once "
    "per wall second, exploration verdicts only during EXPLORATION, no simulator-link "
    "extensions; docs/match.md).",
)
AGENT_MODULE = click.option(
    "--agent-module",
    default="robot_agent",
    show_default=True,
    help="Robot program, run as python -m MODULE with the agent's options.",
)
LOG_LEVEL = click.option(
    "--log-level",
    type=click.Choice(["debug", "info", "warning", "error"]),
    default="info",
    show_default=True,
    help="Log level of every process of a match.",
)
