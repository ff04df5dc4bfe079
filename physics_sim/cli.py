"""``python -m physics_sim`` / ``rcll simulator``: run the physics simulator of the RCLL hall."""

from __future__ import annotations

import asyncio
import dataclasses
import math
import sys
from pathlib import Path

import click

from physics_sim.config import SimConfig
from physics_sim.hub import ClockMode, HubConfig, SimulationHub
from physics_sim.placement import PlacementError, load_placement
from physics_sim.refbox_gate import GateConfig
from physics_sim.refire_guard import DEFAULT_GAP
from physics_sim.service import SimService, SimServiceSettings
from physics_sim.world import World
from rcll_cli.logs import configure_logging, log_options
from rcll_cli.shutdown import stop_on_signals
from wireformat.cli_params import EndpointParam
from wireformat.transport.runner import run as run_loop


@click.command(
    name="simulator",
    help="Run the 2D physics simulator of the RCLL hall: robots connect to the robot-link port "
    "(framed protobuf, package rcll_sim); the simulator follows the referee box's MachineInfo "
    "on its TCP port and reports machine events and its clock (SimTimeSync) there. "
    "Stop with Ctrl-C.",
)
@click.option(
    "--refbox",
    "refbox",
    type=EndpointParam("localhost"),
    default="localhost:4444",
    show_default=True,
    help="Referee box TCP HOST:PORT (emulator or real 2016 refbox).",
)
@click.option(
    "--no-refbox", is_flag=True, help="Run without a referee box (machines from --placement)."
)
@click.option("--robot-host", default="::", show_default=True, help="Address for robot links.")
@click.option(
    "--robot-port", type=int, default=4450, show_default=True, help="TCP port for robot links."
)
@click.option(
    "--speed",
    type=float,
    default=1.0,
    show_default=True,
    help="Simulated seconds per wall second; 0 runs as fast as possible.",
)
@click.option(
    "--lockstep",
    is_flag=True,
    help="Advance only when every connected robot acknowledged the tick (reproducible).",
)
@click.option(
    "--steps-per-tick",
    type=int,
    default=3,
    show_default=True,
    help="Lockstep: physics steps (1/60 s) per tick; 1 makes robots react as fast as paced.",
)
@click.option(
    "--expected-robots",
    type=int,
    default=0,
    show_default=True,
    help="Start the clock only when this many robots said hello.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of every noise source.")
@click.option(
    "--placement",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="JSON file of machine poses, for a referee box that sends zones only.",
)
@click.option(
    "--picture",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Write a top-down PNG of the world here at exit.",
)
@click.option(
    "--processing-time-scale",
    type=float,
    default=1.0,
    show_default=True,
    help="Scale the stations' physical processing times (rulebook ranges at 1.0).",
)
@click.option(
    "--time-sync-hz",
    type=float,
    default=25.0,
    show_default=True,
    help="At most this many SimTimeSync per simulated second, on step boundaries (25: every "
    "2nd 60 Hz step, 30 per simulated second).",
)
@click.option(
    "--time-sync-wall-hz",
    type=float,
    default=25.0,
    show_default=True,
    help="And at most this many per wall second while the referee box does not acknowledge "
    "them (a real refbox: about 25/s at any --speed); 0: no limit (floods a real refbox "
    "above 1x). The emulator acknowledges and paces the simulator instead.",
)
@click.option(
    "--refire-gap",
    type=float,
    default=DEFAULT_GAP,
    show_default=True,
    help="For a referee box that does not acknowledge syncs: wall seconds at least between two "
    "SimTimeSyncs and on each side of a machine event (widened when the referee box stalls). "
    "A real 2016-1 refbox handles an event once per clock-moving sync in its 40 ms cycle (a "
    "base counted twice, a station broken by a repeated 'workpiece arrived'). 0: off.",
)
@click.option(
    "--fresh-refbox",
    is_flag=True,
    help="The referee box was started for this simulator (as rcll sim does): send the clock "
    "at once instead of first reading its GameState (a running game whose clock a stopped "
    "simulator left behind makes the simulator refuse to start).",
)
@click.option(
    "--robot-lead-steps",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="Paced: run at most this many physics steps ahead of the slowest robot's SimTickAck "
    "(robots then get a SimTick per step and must answer it, as in lockstep); a machine too "
    "slow for --speed then runs slower instead of leaving its robots behind. 0: off.",
)
@click.option(
    "--refbox-echoes/--refbox-does-not-echo",
    "refbox_echoes",
    default=None,
    help="Whether the referee box echoes SimTimeSync (the emulator does unless started with "
    "--no-sim-link-extensions; a real refbox does not). Default: find out from the first "
    "sync, waiting up to 2 s (a guess on a loaded machine; the runner always says).",
)
@log_options
def simulator(
    refbox: tuple[str, int],
    no_refbox: bool,
    robot_host: str,
    robot_port: int,
    speed: float,
    lockstep: bool,
    steps_per_tick: int,
    expected_robots: int,
    seed: int,
    placement: Path | None,
    picture: Path | None,
    processing_time_scale: float,
    time_sync_hz: float,
    time_sync_wall_hz: float,
    refire_gap: float,
    fresh_refbox: bool,
    refbox_echoes: bool | None,
    robot_lead_steps: int,
    log_level: str,
    log_file: Path | None,
) -> None:
    configure_logging(log_level, log_file)
    try:
        refbox_host, refbox_port = refbox
        poses = load_placement(placement) if placement else None
    except (click.BadParameter, PlacementError, OSError, ValueError) as error:
        click.echo(f"error: {error}", err=True)
        sys.exit(2)
    if (
        speed < 0
        or processing_time_scale <= 0
        or steps_per_tick < 1
        or not time_sync_hz > 0
        or not time_sync_wall_hz >= 0
        or not refire_gap >= 0
    ):
        click.echo(
            "error: --speed must be >= 0, --processing-time-scale > 0, --steps-per-tick >= 1, "
            "--time-sync-hz > 0, --time-sync-wall-hz >= 0, --refire-gap >= 0",
            err=True,
        )
        sys.exit(2)
    world = World(_sim_config(seed, processing_time_scale), placement=poses)
    hub = SimulationHub(
        world,
        HubConfig(
            mode=ClockMode.LOCKSTEP if lockstep else ClockMode.PACED,
            speed=math.inf if speed == 0 else speed,
            expected_robots=expected_robots,
            steps_per_tick=steps_per_tick,
            time_sync_hz=time_sync_hz,
            time_sync_wall_hz=time_sync_wall_hz,
            refire_gap=refire_gap,
            gate=GateConfig(check_game_clock=not fresh_refbox, echoes=refbox_echoes),
            robot_max_lead=0 if lockstep else robot_lead_steps,
        ),
    )
    settings = SimServiceSettings(
        robot_host=robot_host,
        robot_port=robot_port,
        refbox_host=None if no_refbox else refbox_host,
        refbox_port=refbox_port,
        picture_path=picture,
    )
    try:
        refusal = run_loop(_run(hub, settings))
    except OSError as error:
        click.echo(f"error: {error}", err=True)
        sys.exit(1)
    if refusal is not None:
        click.echo(f"error: not starting: {refusal}", err=True)
        sys.exit(2)


def _sim_config(seed: int, time_scale: float) -> SimConfig:
    base = SimConfig()
    t = base.stations.times

    def scaled(r: tuple[float, float]) -> tuple[float, float]:
        return (r[0] * time_scale, r[1] * time_scale)

    times = dataclasses.replace(
        t, bs=scaled(t.bs), rs=scaled(t.rs), cs=scaled(t.cs), ds=scaled(t.ds)
    )
    stations = dataclasses.replace(base.stations, times=times)
    return dataclasses.replace(base, seed=seed, stations=stations)


async def _run(hub: SimulationHub, settings: SimServiceSettings) -> str | None:
    """Run until SIGINT/SIGTERM; returns why the simulator refused the referee box, if it did."""
    service = SimService(hub, settings)
    await service.start()
    stop = asyncio.Event()
    stop_on_signals(stop)
    waiters = [asyncio.ensure_future(stop.wait()), asyncio.ensure_future(service.refused.wait())]
    await asyncio.wait(waiters, return_when=asyncio.FIRST_COMPLETED)
    for waiter in waiters:
        waiter.cancel()
    await service.close()
    return hub.refusal


def main() -> None:
    simulator(prog_name="python -m physics_sim")
