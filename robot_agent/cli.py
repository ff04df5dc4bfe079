"""``python -m robot_agent`` / ``rcll agent``: run one robot's agent; ``... task``: send it a task.

Heavy modules (the executive and its numpy skills, OpenCV for the light) load only when the
command runs, and OpenCV only off the event loop after the simulator welcomed the robot.
"""

from __future__ import annotations

import asyncio
import sys
from pathlib import Path

import click

from rcll_cli.logs import configure_logging, log_options
from rcll_cli.shutdown import stop_on_signals
from wireformat.transport.runner import run as run_loop


def _parse(parse: object, text: str | None, what: str) -> object:
    if text is None:
        return None
    try:
        return parse(text, what)  # type: ignore[operator]
    except ValueError as error:
        raise click.BadParameter(str(error)) from None


@click.group(
    name="agent",
    invoke_without_command=True,
    help="Run one robot's agent: the simulator's robot link, the team link to the teamserver "
    "(docs/team-link.md) and the referee box's public and team channels.",
)
@click.option("--team-name", default="Carologistics", show_default=True)
@click.option("--color", type=click.Choice(["cyan", "magenta"]), default="cyan", show_default=True)
@click.option("--number", type=int, default=1, show_default=True, help="Robot number (>= 1).")
@click.option(
    "--key",
    default="randomkey",
    show_default=True,
    help="Team key: the referee box's team channel and the team link ('' for plaintext).",
)
@click.option(
    "--sim", "sim_address", default="127.0.0.1:4450", show_default=True, help="Simulator HOST:PORT."
)
@click.option(
    "--teamserver",
    "teamserver_address",
    help="Teamserver HOST:PORT. [127.0.0.1:4460 cyan, 4461 magenta]",
)
@click.option("--refbox-host", default="127.0.0.1", show_default=True, help="Where UDP goes.")
@click.option(
    "--public", "public_ports", default="4445/4444", show_default=True,
    help="Public channel SEND/RECV ports.",
)  # fmt: skip
@click.option(
    "--team", "team_ports", help="Team channel SEND/RECV ports. [4446/4441 cyan, 4447/4442 magenta]"
)
@log_options
@click.pass_context
def agent(
    ctx: click.Context, team_name: str, color: str, number: int, key: str, sim_address: str,
    teamserver_address: str | None, refbox_host: str, public_ports: str, team_ports: str | None,
    log_level: str, log_file: Path | None,
) -> None:  # fmt: skip
    if ctx.invoked_subcommand is not None:
        return
    from robot_agent.shell.settings import AgentSettings, host_port, port_pair

    try:
        teamserver = None
        if teamserver_address is not None:
            teamserver = host_port(teamserver_address, "--teamserver")
        settings = AgentSettings(
            team_name=team_name, color=color, number=number, key=key,
            sim=host_port(sim_address, "--sim"), teamserver=teamserver,
            refbox_host=refbox_host, public=port_pair(public_ports, "--public"),
            team_channel=None if team_ports is None else port_pair(team_ports, "--team"),
        )  # fmt: skip
    except ValueError as error:
        raise click.BadParameter(str(error)) from None
    configure_logging(log_level, log_file)
    sys.exit(run_loop(_run_agent(settings)))


async def _run_agent(settings: object) -> int:
    import structlog

    from robot_agent.shell.service import AgentService
    from robot_agent.shell.settings import AgentSettings

    assert isinstance(settings, AgentSettings)
    service = AgentService(settings)
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    stop_on_signals(stop)
    code = 0
    try:
        await service.start()
        closed = loop.create_task(service.closed())
        stopping = loop.create_task(stop.wait())
        await asyncio.wait({closed, stopping}, return_when=asyncio.FIRST_COMPLETED)
        closed.cancel()
        stopping.cancel()
    except ConnectionRefusedError:
        code = 3  # logged by the service
    except TimeoutError:
        structlog.get_logger("robot_agent").error(
            "no welcome from the simulator", sim=f"{settings.sim[0]}:{settings.sim[1]}",
            robot=settings.number, team=settings.color,
        )  # fmt: skip
        code = 2
    finally:
        await service.close()
    return code


@agent.command(
    name="task",
    help="Play the teamserver for one task: listen on the teamserver port, wait for the "
    "robot's beacon, send the task, print observations and the result. Exits 0 on SUCCESS, "
    "1 on FAIL, 2 on timeout. KIND: explore, move, get-workpiece, prepare-cap, mount-ring, "
    "mount-cap, feed-slide, dispose, deliver.",
)
@click.argument("kind", type=click.Choice(
    ["explore", "move", "get-workpiece", "prepare-cap", "mount-ring", "mount-cap", "feed-slide",
     "dispose", "deliver"]
))  # fmt: skip
@click.option("--color", type=click.Choice(["cyan", "magenta"]), default="cyan", show_default=True)
@click.option("--number", type=int, default=1, show_default=True, help="The robot to task.")
@click.option("--listen", help="HOST:PORT to listen on. [127.0.0.1:4460 cyan, 4461 magenta]")
@click.option(
    "--key",
    default="randomkey",
    show_default=True,
    help="Team key, as the agent's --key ('' for plaintext).",
)
@click.option("--task-id", type=int, default=1, show_default=True)
@click.option("--timeout", type=float, default=300.0, show_default=True, help="Wall seconds.")
@click.option("--machine", default="", help="The station (explore: a guess), e.g. C-CS1.")
@click.option("--zone", type=click.IntRange(1, 24), help="Zone number (explore, move).")
@click.option("--side", type=click.Choice(["", "input", "output"]), default="", help="Explore.")
@click.option(
    "--waypoint", default="", help="Move: a named way-point (Z10, C-CS1-input, C-START1)."
)
@click.option("--point", nargs=3, type=float, help="Move: X Y ORI (field frame).")
@click.option("--base-color", type=click.Choice(["red", "black", "silver"]))
@click.option("--ring-color", type=click.Choice(["blue", "green", "orange", "yellow"]))
@click.option("--cap-color", type=click.Choice(["black", "grey"]))
@click.option("--gate", type=click.IntRange(1, 3), help="Deliver: the gate.")
@click.option("--ring-station", default="", help="Dispose: the slide to put it on.")
def task(
    kind: str, color: str, number: int, listen: str | None, key: str, task_id: int,
    timeout: float,
    machine: str, zone: int | None, side: str, waypoint: str,
    point: tuple[float, float, float] | None, base_color: str | None, ring_color: str | None,
    cap_color: str | None, gate: int | None, ring_station: str,
) -> None:  # fmt: skip
    from field_model import Team
    from robot_agent.shell.settings import host_port
    from robot_agent.task_sender import TaskOptions, TaskSender, build_task
    from wireformat.team_auth import TEAM_LINK_PORTS

    team = Team.CYAN if color == "cyan" else Team.MAGENTA
    try:
        host, port = (
            host_port(listen, "--listen") if listen else ("127.0.0.1", TEAM_LINK_PORTS[color])
        )
        options = TaskOptions(
            kind, machine=machine, zone=zone, side=side, waypoint=waypoint, point=point or None,
            base_color=base_color, ring_color=ring_color, cap_color=cap_color, gate=gate,
            ring_station=ring_station,
        )  # fmt: skip
        message = build_task(team, task_id, number, options)
    except ValueError as error:
        raise click.UsageError(str(error)) from None
    sender = TaskSender(host, port, team, number, message, key=key)
    try:
        result = asyncio.run(sender.run(timeout))
    except TimeoutError:
        click.echo(f"no result within {timeout:g} s", err=True)
        sys.exit(2)
    sys.exit(0 if result.executionResult == result.SUCCESS else 1)


def main() -> None:
    agent(prog_name="python -m robot_agent")
