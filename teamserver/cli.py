"""``python -m teamserver`` / ``rcll teamserver``: run one team's teamserver."""

from __future__ import annotations

import asyncio
import sys
from pathlib import Path
from typing import Any

import click
from pydantic import ValidationError

from rcll_cli.logs import configure_logging, log_options
from rcll_cli.shutdown import stop_on_signals
from wireformat.transport.runner import run as run_loop


def _pair(text: str | None, what: str) -> tuple[int, int] | None:
    if text is None:
        return None
    send, sep, recv = text.partition("/")
    if not sep or not send.isdigit() or not recv.isdigit():
        raise click.BadParameter(f"{what} wants SEND/RECV ports, e.g. 4446/4441, got {text!r}")
    return int(send), int(recv)


@click.command(
    name="teamserver",
    help="Run a team's teamserver: referee-box link, robot server (team link, "
    "docs/team-link.md), SQL store and schedulers. Settings come from defaults for a local "
    "match, --config FILE (YAML/JSON), RCLL_TEAMSERVER_* variables, then these options.",
)
@click.option(
    "--config", "config_file", type=click.Path(exists=True, dir_okay=False, path_type=Path)
)
@click.option("--team-name", help="Team name as the referee box knows it. [Carologistics]")
@click.option("--color", type=click.Choice(["cyan", "magenta"]), help="Team colour. [cyan]")
@click.option(
    "--key",
    help="Team key: referee box's team channel and the team link ('' for plaintext). [randomkey]",
)
@click.option("--store-url", help="SQLAlchemy URL. [sqlite file teamserver-<color>.sqlite]")
@click.option("--match-name", help="Match name in the store (a restart resumes it).")
@click.option("--new-match", is_flag=True, default=None, help="Do not resume: a new match.")
@click.option(
    "--scheduler", type=click.Choice(["exploration", "random"]), help="Exploration scheduler."
)
@click.option("--k", type=float, help="Decay factor k of Algorithm 4. [0.5]")
@click.option("--o-min", type=float, help="Report threshold O_min of Algorithm 4. [25]")
@click.option("--production/--no-production", default=None, help="Play the production phase.")
@click.option("--robot-timeout", type=float, help="Game seconds of silence until a robot is lost.")
@click.option(
    "--robot-wall-silence",
    type=float,
    help="And wall seconds of silence (a starved teamserver reads queued GameStates before "
    "queued beacons). [0.5]",
)
@click.option("--seed", type=int, help="Seed of the schedulers' random choices.")
@click.option("--refbox-host", help="Address the UDP channels send to. [127.0.0.1]")
@click.option("--public", "public_ports", help="Public channel SEND/RECV ports. [4445/4444]")
@click.option("--team", "team_ports", help="Team channel SEND/RECV ports. [by colour]")
@click.option("--robot-port", type=int, help="TCP port for robots. [cyan 4460, magenta 4461]")
@click.option(
    "--bind",
    "robot_host",
    help="Address the robot server listens on ('::' or '0.0.0.0': every interface). [127.0.0.1]",
)
@click.option("--game-speed", type=float, help="First guess of game seconds per wall second.")
@log_options
def teamserver(config_file: Path | None, public_ports: str | None, team_ports: str | None,
               log_level: str, log_file: Path | None, **options: Any) -> None:  # fmt: skip
    from teamserver.settings import load_settings

    configure_logging(log_level, log_file)
    public, team = _pair(public_ports, "--public"), _pair(team_ports, "--team")
    if public is not None:
        options["public_send"], options["public_recv"] = public
    if team is not None:
        options["team_send"], options["team_recv"] = team
    overrides = {k: v for k, v in options.items() if v is not None}
    if options.get("key") == "":
        overrides["key"] = None  # plaintext team channel
    try:
        settings = load_settings(config_file, **overrides)
    except (ValidationError, ValueError, OSError) as error:
        click.echo(f"error: {error}", err=True)
        sys.exit(2)
    from sqlalchemy.exc import SQLAlchemyError

    from teamserver.store.writer import StoreBroken

    try:
        run_loop(_run(settings))
    except (OSError, SQLAlchemyError, StoreBroken) as error:  # a port in use, a broken store
        click.echo(f"error: {error}", err=True)
        sys.exit(1)


async def _run(settings: Any) -> None:
    """Until a signal asks to stop, or the store breaks (then StoreBroken: exit 1)."""
    from teamserver.service import TeamserverService
    from teamserver.store.writer import StoreBroken

    service = TeamserverService(settings)
    await service.start()
    stop = asyncio.Event()
    stop_on_signals(stop)
    waits = [asyncio.ensure_future(stop.wait()), asyncio.ensure_future(service.failed.wait())]
    try:
        await asyncio.wait(waits, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for wait in waits:
            wait.cancel()
        await service.close()
    if service.failure is not None:
        raise StoreBroken(service.failure)


def main() -> None:
    teamserver(prog_name="python -m teamserver")
