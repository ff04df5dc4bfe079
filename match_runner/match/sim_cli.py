"""``rcll sim`` / ``python -m match_runner sim``: the RCLL simulation environment."""

from __future__ import annotations

import asyncio
import datetime
import json
import signal
import sys
from pathlib import Path

import click

from match_runner.match.options import PORT_BASE, PROCESSING_TIME_SCALE, REFBOX_BEHAVIOUR
from match_runner.match.sim_env import GameView, SimEnvironment, SimEnvSettings
from match_runner.processes.child import EnvironmentError_
from match_runner.processes.ports import LOOPBACK_BROADCAST, Ports
from wireformat.cli_params import TEAM_KEY


@click.command(
    name="sim",
    help="Start the referee-box emulator and the simulator together as one RCLL simulation "
    "environment, show where robots and team software connect, follow the game, and stop both "
    "on Ctrl-C or when either dies. Leaves a run folder with both logs, the game report, a "
    "top-down picture and a summary.",
)
@click.option(
    "--seed", type=int, default=0, show_default=True, help="Seed of the game and the world."
)
@click.option(
    "--fixture",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Fixed game parameterisation (YAML/JSON), e.g. refbox_emulator/fixtures/f16.yaml.",
)
@click.option(
    "--speed",
    type=float,
    default=1.0,
    show_default=True,
    help="Simulated seconds per wall second (0: as fast as possible).",
)
@click.option(
    "--lockstep", is_flag=True, help="Advance only when every robot acknowledged the tick."
)
@click.option(
    "--robot-lead-steps",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="Paced: the simulator runs at most this many physics steps ahead of the slowest "
    "robot, which then answers a SimTick per step (as in lockstep); 0: off.",
)
@click.option(
    "--expected-robots",
    type=int,
    default=0,
    show_default=True,
    help="Start the clock only when this many robots are connected.",
)
@click.option("--cyan", help="Team name playing cyan (set on the referee box at start).")
@click.option("--magenta", help="Team name playing magenta.")
@click.option(
    "--team-key", "team_keys", type=TEAM_KEY, multiple=True, help="Team channel key (repeat)."
)
@PORT_BASE
@PROCESSING_TIME_SCALE
@click.option(
    "--sim-link-extensions/--no-sim-link-extensions",
    default=True,
    show_default=True,
    help="Let the emulator echo SimTimeSync and push MachineInfo changes to the simulator "
    "(same game at every speed); --no-... makes that link behave as a real 2016 refbox's.",
)
@REFBOX_BEHAVIOUR
@click.option(
    "--udp-host",
    default=LOOPBACK_BROADCAST,
    show_default=True,
    help="Where the referee box sends its UDP channels: a broadcast address lets a teamserver "
    "and its agents on one host all hear them (a unicast address reaches only one of them).",
)
@click.option(
    "--run-dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Run folder (default: runs/sim-<date>-<time>).",
)
@click.option(
    "--until-game-over", is_flag=True, help="Stop by itself when the game reaches POST_GAME."
)
def sim(
    seed: int,
    fixture: Path | None,
    speed: float,
    lockstep: bool,
    robot_lead_steps: int,
    expected_robots: int,
    cyan: str | None,
    magenta: str | None,
    team_keys: tuple[tuple[str, str], ...],
    port_base: int,
    processing_time_scale: float,
    sim_link_extensions: bool,
    refbox_behaviour: str,
    udp_host: str,
    run_dir: Path | None,
    until_game_over: bool,
) -> None:
    if run_dir is None:
        run_dir = Path("runs") / f"sim-{datetime.datetime.now():%Y%m%d-%H%M%S}"
    settings = SimEnvSettings(
        run_dir=run_dir,
        seed=seed,
        fixture=fixture,
        speed=speed,
        lockstep=lockstep,
        robot_lead_steps=robot_lead_steps,
        expected_robots=expected_robots,
        ports=Ports.offset(port_base),
        cyan=cyan,
        magenta=magenta,
        team_keys=team_keys,
        processing_time_scale=processing_time_scale,
        sim_link_extensions=sim_link_extensions and refbox_behaviour == "emulator",
        refbox_behaviour=refbox_behaviour,
        udp_host=udp_host,
    )
    try:
        summary = asyncio.run(_run(settings, until_game_over))
    except EnvironmentError_ as error:
        click.echo(f"error: {error}", err=True)
        sys.exit(1)
    click.echo(json.dumps(summary.get("score"), indent=None))


async def _run(settings: SimEnvSettings, until_game_over: bool) -> dict[str, object]:
    tty = sys.stdout.isatty()
    last_print = [0.0]

    def progress(view: GameView) -> None:
        loop_time = asyncio.get_running_loop().time()
        if tty:
            click.echo("\r" + view.line() + "   ", nl=False)
        elif loop_time - last_print[0] >= 5.0:  # a line every 5 s when logged to a file
            last_print[0] = loop_time
            click.echo(view.line())

    env = SimEnvironment(settings, on_progress=progress)
    async with env:
        click.echo(env.connection_help())
        click.echo("Ctrl-C stops both processes.")
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
        waiters = [asyncio.ensure_future(stop.wait()), asyncio.ensure_future(env.died.wait())]
        if until_game_over:
            waiters.append(asyncio.ensure_future(env.game_over.wait()))
        await asyncio.wait(waiters, return_when=asyncio.FIRST_COMPLETED)
        for w in waiters:
            w.cancel()
        if env.died.is_set():
            for child in (env.refbox, env.simulator):
                if not child.running:
                    click.echo(
                        f"\n{child.name} exited with code {child.returncode}:\n{child.tail()}",
                        err=True,
                    )
    if tty:
        click.echo()
    summary = json.loads((settings.run_dir / "summary.json").read_text())
    click.echo(f"run folder: {settings.run_dir}")
    return summary  # type: ignore[no-any-return]
