"""``rcll referee``: drive a game over the referee box's TCP port, like the refbox's own shell and
instruct tools: team names, start, pause, phase, robot maintenance, manual deliveries, and a
live view. It speaks only the refbox protocol, so it works against a real referee box too.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys
from collections.abc import Callable

import click
from google.protobuf.message import Message

from wireformat.jsonmap import one_line
from wireformat.msgs.llsf_msgs import (
    GameInfo_pb2,
    GameState_pb2,
    OrderInfo_pb2,
    RobotCommands_pb2,
    Team_pb2,
)
from wireformat.timestamps import seconds
from wireformat.transport import Received, StreamClient

STATES = [s for s in GameState_pb2.GameState.State.keys()]  # noqa: SIM118
PHASES = [p for p in GameState_pb2.GameState.Phase.keys()]  # noqa: SIM118
TEAMS = {"cyan": Team_pb2.CYAN, "magenta": Team_pb2.MAGENTA}


def describe(state: GameState_pb2.GameState) -> str:
    """One line: phase, state, game time, team names and points."""
    t = seconds(state.game_time)
    cyan = state.team_cyan or "-"
    magenta = state.team_magenta or "-"
    return (
        f"{GameState_pb2.GameState.Phase.Name(state.phase):<11} "
        f"{GameState_pb2.GameState.State.Name(state.state):<10} t={t:7.1f}s  "
        f"cyan {cyan} {state.points_cyan}  magenta {magenta} {state.points_magenta}"
    )


async def _session(
    host: str,
    port: int,
    messages: list[Message],
    accept: Callable[[GameState_pb2.GameState], bool],
    timeout: float,
) -> GameState_pb2.GameState | None:
    """Connect, send, and return the first GameState that ``accept`` takes (None on timeout)."""
    states: asyncio.Queue[GameState_pb2.GameState] = asyncio.Queue()

    def on_message(received: Received) -> None:
        if isinstance(received.message, GameState_pb2.GameState):
            states.put_nowait(received.message)

    client = StreamClient(host, port, on_message=on_message, reconnect=False)
    await client.start()
    try:
        try:
            await client.wait_connected(timeout)
        except TimeoutError:
            raise click.ClickException(
                f"no referee box at {host}:{port} ({client.last_error or 'timeout'})"
            ) from None
        for message in messages:
            client.send(message)
        deadline = asyncio.get_running_loop().time() + timeout
        while (left := deadline - asyncio.get_running_loop().time()) > 0:
            try:
                state = await asyncio.wait_for(states.get(), left)
            except TimeoutError:
                break
            if accept(state):
                return state
        return None
    finally:
        await client.close()


def _run(
    ctx: click.Context, messages: list[Message], accept: Callable[[GameState_pb2.GameState], bool]
) -> None:
    host, port, timeout = ctx.obj["host"], ctx.obj["port"], ctx.obj["timeout"]
    state = asyncio.run(_session(host, port, messages, accept, timeout))
    if state is None:
        click.echo(f"sent; no GameState confirmed it within {timeout:g} s", err=True)
        sys.exit(1)
    click.echo(describe(state))


@click.group(help="Drive a game on a referee box (the emulator or a real one) over its TCP port.")
@click.option("--host", default="localhost", show_default=True, help="Referee box host.")
@click.option("--port", default=4444, show_default=True, help="Referee box TCP port.")
@click.option("--timeout", default=5.0, show_default=True, help="Seconds to wait for the refbox.")
@click.pass_context
def referee(ctx: click.Context, host: str, port: int, timeout: float) -> None:
    ctx.obj = {"host": host, "port": port, "timeout": timeout}


@referee.command(help="Set the team names (and so the team channels' encryption keys).")
@click.option("--cyan", help="Team name playing cyan.")
@click.option("--magenta", help="Team name playing magenta.")
@click.pass_context
def teams(ctx: click.Context, cyan: str | None, magenta: str | None) -> None:
    if cyan is None and magenta is None:
        raise click.UsageError("give --cyan and/or --magenta")
    messages: list[Message] = []
    if cyan is not None:
        messages.append(GameInfo_pb2.SetTeamName(team_name=cyan, team_color=Team_pb2.CYAN))
    if magenta is not None:
        messages.append(GameInfo_pb2.SetTeamName(team_name=magenta, team_color=Team_pb2.MAGENTA))
    _run(
        ctx,
        messages,
        lambda s: (
            (cyan is None or s.team_cyan == cyan) and (magenta is None or s.team_magenta == magenta)
        ),
    )


@referee.command(help="Set the game state: INIT (reset), WAIT_START, RUNNING or PAUSED.")
@click.argument("state", type=click.Choice(STATES, case_sensitive=False))
@click.pass_context
def state(ctx: click.Context, state: str) -> None:
    value = GameState_pb2.GameState.State.Value(state.upper())
    _set_state(ctx, value)


def _set_state(ctx: click.Context, value: int) -> None:
    _run(ctx, [GameState_pb2.SetGameState(state=value)], lambda s: s.state == value)  # type: ignore[arg-type]


@referee.command(help="Start (or resume) the game: state RUNNING.")
@click.pass_context
def start(ctx: click.Context) -> None:
    _set_state(ctx, GameState_pb2.GameState.RUNNING)


@referee.command(help="Pause the game: state PAUSED (game time stands still).")
@click.pass_context
def pause(ctx: click.Context) -> None:
    _set_state(ctx, GameState_pb2.GameState.PAUSED)


@referee.command(help="Jump to a phase: PRE_GAME, SETUP, EXPLORATION, PRODUCTION or POST_GAME.")
@click.argument("phase", type=click.Choice(PHASES, case_sensitive=False))
@click.pass_context
def phase(ctx: click.Context, phase: str) -> None:
    value = GameState_pb2.GameState.Phase.Value(phase.upper())
    _run(ctx, [GameState_pb2.SetGamePhase(phase=value)], lambda s: s.phase == value)


@referee.command(help="Send a robot to maintenance, or (--end) bring it back.")
@click.option("--team", type=click.Choice(list(TEAMS)), required=True)
@click.option("--robot", type=int, required=True, help="Robot (jersey) number.")
@click.option("--end", is_flag=True, help="End the maintenance.")
@click.pass_context
def maintenance(ctx: click.Context, team: str, robot: int, end: bool) -> None:
    msg = RobotCommands_pb2.SetRobotMaintenance(
        robot_number=robot, maintenance=not end, team_color=TEAMS[team]
    )
    _run(ctx, [msg], lambda s: True)


@referee.command(help="Record a delivery of an order by id (the referee's manual fallback).")
@click.option("--team", type=click.Choice(list(TEAMS)), required=True)
@click.option("--order", "order_id", type=int, required=True)
@click.pass_context
def deliver(ctx: click.Context, team: str, order_id: int) -> None:
    msg = OrderInfo_pb2.SetOrderDelivered(team_color=TEAMS[team], order_id=order_id)
    _run(ctx, [msg], lambda s: True)


@referee.command(help="Print the game state once.")
@click.pass_context
def status(ctx: click.Context) -> None:
    _run(ctx, [], lambda s: True)


@referee.command(help="Show every message the referee box sends to TCP clients, live (Ctrl-C).")
@click.option("--duration", type=float, help="Stop after this many seconds.")
@click.option("--all", "everything", is_flag=True, help="All messages, not only GameState.")
@click.pass_context
def watch(ctx: click.Context, duration: float | None, everything: bool) -> None:
    host, port = ctx.obj["host"], ctx.obj["port"]

    def on_message(received: Received) -> None:
        message = received.message
        if isinstance(message, GameState_pb2.GameState):
            click.echo(describe(message))
        elif everything:
            click.echo(f"{message.DESCRIPTOR.full_name} {one_line(message)}")
        sys.stdout.flush()

    async def run() -> None:
        async with StreamClient(host, port, on_message=on_message):
            await asyncio.sleep(duration if duration is not None else float("inf"))

    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(run())
