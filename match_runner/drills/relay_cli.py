"""``rcll relay``: the drills' fault relays as a program of their own (``drills/relay.py``)."""

from __future__ import annotations

import asyncio
import sys
from collections.abc import Coroutine
from typing import Any

import click

from match_runner.drills.relay import LossPolicy, TcpDelayProxy, UdpRelay
from rcll_cli.shutdown import stop_on_signals
from wireformat.cli_params import EndpointParam

ENDPOINT = EndpointParam()


@click.group(
    name="relay",
    help="Fault relays on loopback for robustness drills: a lossy UDP relay for a referee-box "
    "channel, a delaying TCP proxy for a robot link. Plain sockets, no privileges; Ctrl-C stops "
    "and prints what was relayed.",
)
def relay() -> None:
    pass


@relay.command(
    name="udp",
    help="Receive datagrams on LISTEN and forward them to TARGET (a broadcast address is fine), "
    "dropping each one with probability --drop, seeded. One relay per direction: e.g. the referee "
    "box sends a team channel to LISTEN and the relay forwards to 127.255.255.255:<team port>.",
)
@click.argument("listen", type=ENDPOINT)
@click.argument("target", type=ENDPOINT)
@click.option("--drop", type=click.FloatRange(0, 1), default=0.2, show_default=True,
              help="Share of the datagrams dropped.")  # fmt: skip
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of which datagrams are dropped.")  # fmt: skip
def udp(listen: tuple[str, int], target: tuple[str, int], drop: float, seed: int) -> None:
    async def run() -> str:
        relay = UdpRelay(listen, target, LossPolicy(drop, seed))
        await relay.start()
        click.echo(f"relaying udp {listen[0]}:{relay.port} -> {target[0]}:{target[1]}, "
                   f"dropping {drop:.0%} (seed {seed})", err=True)  # fmt: skip
        await _until_stopped()
        relay.close()
        s = relay.stats
        return f"received {s.received}, forwarded {s.forwarded}, dropped {s.dropped}"

    _main(run())


@relay.command(
    name="tcp",
    help="Accept TCP connections on LISTEN and forward each to TARGET, both ways, every chunk "
    "--delay seconds late and in order: a slow robot link (point a robot at LISTEN).",
)
@click.argument("listen", type=ENDPOINT)
@click.argument("target", type=ENDPOINT)
@click.option("--delay", type=click.FloatRange(min=0), default=0.2, show_default=True,
              help="Seconds each chunk is held, in each direction.")  # fmt: skip
def tcp(listen: tuple[str, int], target: tuple[str, int], delay: float) -> None:
    async def run() -> str:
        proxy = TcpDelayProxy(listen, target, delay)
        await proxy.start()
        click.echo(f"relaying tcp {listen[0]}:{proxy.port} -> {target[0]}:{target[1]}, "
                   f"{delay:g} s late each way", err=True)  # fmt: skip
        await _until_stopped()
        await proxy.close()
        return f"connections {proxy.connections}"

    _main(run())


async def _until_stopped() -> None:
    stop = asyncio.Event()
    stop_on_signals(stop)
    await stop.wait()


def _main(run: Coroutine[Any, Any, str]) -> None:
    try:
        click.echo(asyncio.run(run), err=True)
    except OSError as error:  # e.g. the port is taken
        click.echo(f"error: {error}", err=True)
        sys.exit(1)
