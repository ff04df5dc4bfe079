"""``python -m refbox_emulator`` / ``rcll refbox``: run the 2016 referee-box emulator."""

from __future__ import annotations

import asyncio
import contextlib
import signal
import sys
from pathlib import Path

import click

from rcll_cli.logs import configure_logging, log_options
from rcll_cli.shutdown import stop_on_signals
from refbox_emulator.config import (
    Behaviour,
    EmulatorConfig,
    MachineDriver,
    load_config,
    load_fixture,
)
from refbox_emulator.engine import RefereeBox
from refbox_emulator.service import RefboxService
from refbox_emulator.settings import PeerSettings, RefboxSettings
from wireformat.cli_params import TEAM_KEY
from wireformat.transport.runner import run as run_loop


def _peer(host: str, text: str, what: str) -> PeerSettings:
    send, sep, recv = text.partition("/")
    if not sep or not send.isdigit() or not recv.isdigit():
        raise click.BadParameter(f"{what} wants SEND/RECV ports, e.g. 4441/4446, got {text!r}")
    return PeerSettings(host=host, send_port=int(send), recv_port=int(recv))


@click.command(
    name="refbox",
    help="Run the RCLL referee-box emulator (2016 rules, refbox tag 2016-1 wire format). "
    "Defaults are the real refbox's local setup: TCP 4444, public 4444/4445, cyan 4441/4446, "
    "magenta 4442/4447 on 127.0.0.1. Stop with Ctrl-C; the game report is written at the end.",
)
@click.option("--seed", type=int, help="Seed of the field, signals, orders and down periods.")
@click.option(
    "--fixture",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="YAML/JSON file with a fixed game parameterisation (instead of --seed).",
)
@click.option(
    "--config",
    "config_file",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="YAML/JSON file with the full emulator configuration.",
)
@click.option(
    "--host",
    default="127.0.0.1",
    show_default=True,
    help="Address the UDP peers send to (a broadcast address on a real network).",
)
@click.option("--tcp-port", type=int, default=4444, show_default=True, help="TCP control port.")
@click.option(
    "--public",
    "public_ports",
    default="4444/4445",
    show_default=True,
    help="Public channel SEND/RECV ports.",
)
@click.option(
    "--cyan",
    "cyan_ports",
    default="4441/4446",
    show_default=True,
    help="Cyan team channel SEND/RECV ports.",
)
@click.option(
    "--magenta",
    "magenta_ports",
    default="4442/4447",
    show_default=True,
    help="Magenta team channel SEND/RECV ports.",
)
@click.option(
    "--team-key",
    "team_keys",
    type=TEAM_KEY,
    multiple=True,
    help="TEAM=KEY crypto key of a team's channel (repeat). Default Carologistics=randomkey.",
)
@click.option("--team", "teams", multiple=True, help="Known team name (repeat; sent in GameInfo).")
@click.option(
    "--speed",
    type=float,
    default=1.0,
    show_default=True,
    help="Run the wall clock this many times faster (ignored while a simulator sends SimTimeSync).",
)
@click.option(
    "--wait-for-simulator",
    is_flag=True,
    help="Let time stand until a simulator sends SimTimeSync, then run on its time exactly "
    "(reproducible simulated games).",
)
@click.option(
    "--sim-link-extensions/--no-sim-link-extensions",
    default=True,
    show_default=True,
    help="Towards a simulator: echo each SimTimeSync after its tick and send MachineInfo in "
    "every tick it changed (emulator extensions); --no-... behaves as a real 2016 refbox.",
)
@click.option(
    "--behave",
    "behaviour",
    type=click.Choice([b.value for b in Behaviour]),
    default=None,
    help="emulator (default): the emulator's own timing. real-2016-1: as the real refbox of "
    "tag 2016-1 where a team can tell: rules in 40 ms wall-time cycles with its message "
    "re-fire (a SetMachineState, MachineAddBase or SetOrderDeliveredByColor handled once per "
    "SimTimeSync of its cycle), GameState and every periodic message on the wall clock, "
    "exploration verdicts only during EXPLORATION, no simulator-link extensions.",
)
@click.option(
    "--machines",
    type=click.Choice([d.value for d in MachineDriver]),
    default=None,
    help="Who drives the machines: auto (internal model until a simulator speaks), "
    "internal, simulator, manual.",
)
@click.option(
    "--report",
    "report_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Write the JSON game report here at game end, on SIGUSR1 and on exit.",
)
@click.option("--quit-after-game", is_flag=True, help="Exit once the game reaches POST_GAME.")
@click.option(
    "--max-time-jump",
    type=click.FloatRange(min=0, min_open=True),
    default=60.0,
    show_default=True,
    help="Drop a SimTimeSync that moves the clock forward by more than this (seconds).",
)
@click.option(
    "--max-connections",
    type=click.IntRange(min=1),
    default=128,
    show_default=True,
    help="TCP clients accepted at once; more are closed at once.",
)
@click.option(
    "--partial-frame-timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=10.0,
    show_default=True,
    help="Wall seconds a TCP client may take to finish a frame it started.",
)
@log_options
def refbox(
    seed: int | None,
    fixture: Path | None,
    config_file: Path | None,
    host: str,
    tcp_port: int,
    public_ports: str,
    cyan_ports: str,
    magenta_ports: str,
    team_keys: tuple[tuple[str, str], ...],
    teams: tuple[str, ...],
    speed: float,
    wait_for_simulator: bool,
    sim_link_extensions: bool,
    behaviour: str | None,
    machines: str | None,
    report_path: Path | None,
    quit_after_game: bool,
    max_time_jump: float,
    max_connections: int,
    partial_frame_timeout: float,
    log_level: str,
    log_file: Path | None,
) -> None:
    configure_logging(log_level, log_file)
    try:
        config = load_config(config_file) if config_file else EmulatorConfig()
        updates: dict[str, object] = {}
        if seed is not None:
            updates["seed"] = seed
        if fixture is not None:
            updates["fixture"] = load_fixture(fixture)
        if team_keys:
            updates["crypto_keys"] = dict(team_keys)
        if teams:
            updates["known_teams"] = list(teams)
        if machines is not None:
            updates["machine_driver"] = MachineDriver(machines)
        if not sim_link_extensions:
            updates["simulator_link_extensions"] = False
        if behaviour is not None:
            updates["behaviour"] = Behaviour(behaviour)
        config = EmulatorConfig.model_validate({**config.model_dump(), **updates})
        settings = RefboxSettings(
            tcp_port=tcp_port,
            public=_peer(host, public_ports, "--public"),
            cyan=_peer(host, cyan_ports, "--cyan"),
            magenta=_peer(host, magenta_ports, "--magenta"),
            speed=speed,
            wait_for_simulator=wait_for_simulator,
            report_path=report_path,
            quit_after_game=quit_after_game,
            max_time_jump=max_time_jump,
            max_connections=max_connections,
            partial_frame_timeout=partial_frame_timeout,
        )
    except (ValueError, OSError) as error:
        click.echo(f"error: {error}", err=True)
        sys.exit(2)
    try:
        run_loop(_run(RefereeBox(config), settings))
    except OSError as error:  # e.g. a port already in use
        click.echo(f"error: {error}", err=True)
        sys.exit(1)


async def _run(engine: RefereeBox, settings: RefboxSettings) -> None:
    service = RefboxService(engine, settings)
    await service.start()
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    stop_on_signals(stop)
    with contextlib.suppress(NotImplementedError, AttributeError):
        loop.add_signal_handler(signal.SIGUSR1, service.write_report)
    waiters = [asyncio.ensure_future(stop.wait())]
    if settings.quit_after_game:
        waiters.append(asyncio.ensure_future(service.game_over.wait()))
    await asyncio.wait(waiters, return_when=asyncio.FIRST_COMPLETED)
    for w in waiters:
        w.cancel()
    await service.close()
    click.echo(engine.game_report().summary(), err=True)


def main() -> None:
    refbox(prog_name="python -m refbox_emulator")
