"""``rcll match`` / ``python -m match_runner match``: a whole match on this machine."""

from __future__ import annotations

import asyncio
import datetime
import signal
import sys
from pathlib import Path
from typing import Any

import click

from match_runner.match.match import Match, MatchError
from match_runner.match.options import (
    AGENT_MODULE,
    LOG_LEVEL,
    PORT_BASE,
    PROCESSING_TIME_SCALE,
    REFBOX_BEHAVIOUR,
)
from match_runner.match.progress import MatchProgress
from match_runner.match.settings import (
    PHASES,
    Color,
    MatchSettings,
    TeamEntry,
)
from match_runner.match.summary import summary_table
from match_runner.processes.ports import LOOPBACK_BROADCAST, Ports
from wireformat.cli_params import ENDPOINT

EXIT_NOT_PLAYED, EXIT_INTERRUPTED = 1, 130
#: a real refbox's local setup (its config's comm/*-peer send-port/recv-port)
REFBOX_CHANNELS = {"public": (4444, 4445), "cyan": (4441, 4446), "magenta": (4442, 4447)}


def channel_pair(text: str | None, what: str) -> tuple[int, int] | None:
    """``SEND/RECV`` (the referee box's own ports) -> ``(send, recv)``."""
    if text is None:
        return None
    send, sep, recv = text.partition("/")
    if not sep or not send.isdigit() or not recv.isdigit():
        raise click.BadParameter(f"{what} wants SEND/RECV ports, e.g. 4441/4446, got {text!r}")
    return int(send), int(recv)


def match_ports(
    port_base: int, refbox: tuple[str, int] | None, channels: dict[str, str | None]
) -> Ports:
    """The match's ports: every one from ``--port-base``; with an external referee box, its
    TCP port and channel pairs from ``--refbox`` and ``--refbox-public/cyan/magenta``."""
    pairs = {name: channel_pair(text, f"--refbox-{name}") for name, text in channels.items()}
    if refbox is None:
        given = [f"--refbox-{name}" for name, pair in pairs.items() if pair is not None]
        if given:
            raise click.BadParameter(f"{', '.join(given)} only with --refbox HOST:PORT")
        return Ports.offset(port_base)
    own = Ports.offset(port_base)
    chosen = {name: pairs[name] or REFBOX_CHANNELS[name] for name in REFBOX_CHANNELS}
    return Ports(
        refbox_tcp=refbox[1], public=chosen["public"], cyan=chosen["cyan"],
        magenta=chosen["magenta"], robots=own.robots, teamservers=own.teamservers,
    )  # fmt: skip


def per_team(values: tuple[str, ...], what: str) -> dict[str, str]:
    """``VALUE`` (both teams) or ``cyan=VALUE`` / ``magenta=VALUE``, later ones win."""
    out: dict[str, str] = {}
    for text in values:
        color, sep, value = text.partition("=")
        if not sep:
            out["cyan"] = out["magenta"] = text
        elif color in ("cyan", "magenta"):
            out[color] = value
        else:
            raise click.BadParameter(f"{what}: want VALUE or cyan=VALUE / magenta=VALUE: {text!r}")
    return out


def _teams(
    count: int, names: dict[str, str], keys: dict[str, str], **knobs: dict[str, str]
) -> tuple[TeamEntry, ...]:
    colors: list[Color] = ["cyan", "magenta"][:count]  # type: ignore[assignment]
    defaults = {"cyan": ("Carologistics", "randomkey"), "magenta": ("GRIPS", "grips-key")}
    teams = []
    for color in colors:
        k = knobs
        try:
            teams.append(
                TeamEntry(
                    name=names.get(color, defaults[color][0]),
                    color=color,
                    key=keys.get(color, defaults[color][1]),
                    robots=int(k["robots"].get(color, 3)),
                    scheduler=k["scheduler"].get(color, "exploration"),  # type: ignore[arg-type]
                    k=float(k["k"].get(color, 0.5)),
                    o_min=float(k["o_min"].get(color, 25)),
                )
            )
        except ValueError as error:
            raise click.BadParameter(str(error)) from None
    return tuple(teams)


@click.command(
    name="match",
    help="Play a whole RCLL match on this machine: the referee-box emulator, the simulator, a "
    "teamserver per team and robot agents as child processes on loopback. The runner names the "
    "teams and starts the game over the referee box's TCP port as a referee does, shows the "
    "progress, stops everything at the end (or on Ctrl-C, or when a process dies) and leaves a "
    "folder with every log, the stores, the game report, the field picture and summary.json. "
    "Per-team options take VALUE (both teams) or cyan=VALUE / magenta=VALUE.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the game and world.")
@click.option("--fixture", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              help="Fixed game (YAML/JSON), e.g. refbox_emulator/fixtures/f16.yaml.")  # fmt: skip
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Game seconds per wall second (0: as fast as possible).")  # fmt: skip
@click.option("--lockstep", is_flag=True, help="The world waits for every robot.")
@click.option("--teams", "team_count", type=click.IntRange(1, 2), default=2, show_default=True,
              help="1: cyan only; 2: cyan and magenta.")  # fmt: skip
@click.option("--name", "names", multiple=True, help="Team name [Carologistics / GRIPS].")
@click.option("--key", "keys", multiple=True, help="Team channel key [randomkey / grips-key].")
@click.option("--robots", multiple=True, help="Robots per team [3].")
@click.option("--scheduler", multiple=True, help="exploration (Algorithm 4) or random.")
@click.option("--k", "k_values", multiple=True, help="Decay factor k of Algorithm 4 [0.5].")
@click.option("--o-min", "o_min_values", multiple=True, help="Report threshold O_min [25].")
@click.option("--phases", default="exploration,production", show_default=True,
              help="Phases to play, comma-separated.")  # fmt: skip
@click.option("--exploration-time", type=float, help="End exploration after this many s [240].")
@click.option("--production-time", type=float, help="End production after this many s [900].")
@click.option("--end-after-deliveries", type=int,
              help="End the game once this many products were delivered.")  # fmt: skip
@click.option("--run-dir", type=click.Path(file_okay=False, path_type=Path),
              help="Match folder [runs/match-<date>-<time>].")  # fmt: skip
@PORT_BASE
@click.option("--refbox", type=ENDPOINT,
              help="Play against this running referee box (a real 2016-1 refbox) instead of "
              "starting the emulator (its team names and keys: --name, --key).")  # fmt: skip
@REFBOX_BEHAVIOUR
@click.option("--refbox-udp-host", "udp_host", default=LOOPBACK_BROADCAST, show_default=True,
              help="Where the team programs send the referee box's UDP channels (and the "
              "emulator sends them): a broadcast address, so that every program of a team "
              "hears it; a real refbox must send its peers there too.")  # fmt: skip
@click.option("--refbox-public", help="With --refbox: its public channel's SEND/RECV ports "
              "(its config's public-peer send-port/recv-port) [4444/4445].")  # fmt: skip
@click.option("--refbox-cyan", help="With --refbox: its cyan channel's SEND/RECV ports "
              "[4441/4446].")  # fmt: skip
@click.option("--refbox-magenta", help="With --refbox: its magenta channel's SEND/RECV ports "
              "[4442/4447].")  # fmt: skip
@click.option("--referee-only", is_flag=True,
              help="With --refbox: start nothing, only play the referee and write the summary; "
              "the simulator, teamservers and agents run already and log into --run-dir "
              "(docker-compose.yml's referee service).")  # fmt: skip
@click.option("--refbox-report", type=click.Path(dir_okay=False, path_type=Path),
              help="With --refbox: our emulator's JSON game report (its --report), read at "
              "the end for the summary; without it the summary is what the runner saw over "
              "TCP.")  # fmt: skip
@AGENT_MODULE
@PROCESSING_TIME_SCALE
@click.option("--startup-timeout", type=float, default=60.0, show_default=True,
              help="Wall seconds each start step may take.")  # fmt: skip
@LOG_LEVEL
def match(team_count: int, names: tuple[str, ...], keys: tuple[str, ...], robots: tuple[str, ...],
          scheduler: tuple[str, ...], k_values: tuple[str, ...], o_min_values: tuple[str, ...],
          phases: str, run_dir: Path | None, port_base: int, refbox: tuple[str, int] | None,
          refbox_public: str | None, refbox_cyan: str | None, refbox_magenta: str | None,
          **options: Any) -> None:  # fmt: skip
    chosen = tuple(p.strip() for p in phases.split(",") if p.strip())
    if any(p not in PHASES for p in chosen):
        raise click.BadParameter(f"phases are among {', '.join(PHASES)}: {phases!r}")
    for name in per_team(scheduler, "--scheduler").values():
        if name not in ("exploration", "random"):
            raise click.BadParameter(f"--scheduler: exploration or random, not {name!r}")
    teams = _teams(
        team_count, per_team(names, "--name"), per_team(keys, "--key"),
        robots=per_team(robots, "--robots"), scheduler=per_team(scheduler, "--scheduler"),
        k=per_team(k_values, "--k"), o_min=per_team(o_min_values, "--o-min"),
    )  # fmt: skip
    run_dir = run_dir or Path("runs") / f"match-{datetime.datetime.now():%Y%m%d-%H%M%S}"
    channels = {"public": refbox_public, "cyan": refbox_cyan, "magenta": refbox_magenta}
    ports = match_ports(port_base, refbox, channels)
    try:
        settings = MatchSettings(
            run_dir=run_dir, teams=teams, phases=chosen,  # type: ignore[arg-type]
            ports=ports, refbox=refbox, **options,
        )  # fmt: skip
    except ValueError as error:
        raise click.BadParameter(str(error)) from None
    sys.exit(asyncio.run(run_match(settings)))


async def run_match(settings: MatchSettings) -> int:
    """Play the match with progress on the console; the exit status."""
    tty = sys.stdout.isatty()
    every = 2.0 if tty else 10.0
    last = [-every]

    def progress(view: MatchProgress) -> None:
        now = asyncio.get_running_loop().time()
        if now - last[0] >= every:
            last[0] = now
            click.echo(view.text(), nl=True)

    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    teams = ", ".join(
        f"{t.color} {t.name} ({t.robots} robots, {t.scheduler})" for t in settings.teams
    )
    refbox = (
        f"referee box {settings.refbox_address()}"
        + (" (referee only)" if settings.referee_only else "")
        + "; "
        if settings.refbox
        else ""
    )
    click.echo(
        f"match folder {settings.run_dir}; {refbox}{settings.clock()}; {teams}; "
        f"phases {'+'.join(settings.phases)}; Ctrl-C stops"
    )
    game = Match(settings, on_progress=progress, stop=stop)
    status = 0
    summary: dict[str, Any] | None
    try:
        summary = await game.play()
    except MatchError as error:
        click.echo(f"error: the match could not be played: {error}", err=True)
        status = EXIT_NOT_PLAYED
        summary = game.summary
    if summary is not None:
        click.echo(summary_table(summary))
        if status == 0 and not summary["played"]:
            status = EXIT_INTERRUPTED if stop.is_set() else EXIT_NOT_PLAYED
    click.echo(f"match folder: {settings.run_dir}")
    return status
