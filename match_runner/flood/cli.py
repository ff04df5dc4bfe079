"""``rcll flood``: hostile input on every listening socket of every service, measured."""

from __future__ import annotations

import asyncio
import sys
import time
from pathlib import Path

import click

from match_runner.flood.run import FloodReport, FloodSettings, run_flood
from match_runner.flood.services import SOCKETS
from match_runner.flood.verdict import (
    RSS_BOUND_KIB,
    all_ok,
    counted_drops,
    expected_received,
    judge,
    rss_ok,
)


def _mib(kib: int) -> str:
    return f"{kib / 1024:.1f}"


def table(report: FloodReport) -> str:
    """The per-socket table (and one line per service)."""
    services = {s.name: s for s in report.services}
    lines = []
    for r in report.sockets:
        verdict = judge(r, services[r.service])
        sent, rounds = r.sent, r.legit.rounds
        drops = counted_drops(r)
        rate = sent.total / sent.seconds if sent.seconds else 0.0
        lines += [
            f"== {r.socket} ({r.label}, {r.service}) " + ("PASS" if verdict.ok else "FAIL"),
            f"  sent        {sent.total} frames in {sent.seconds:.1f} s ({rate:,.0f}/s)"
            + (f", {sent.connections} connections" if sent.connections else ""),
            "  by kind     " + ", ".join(f"{k} {n}" for k, n in sorted(sent.frames.items())),
        ]
        if r.stallers:
            lines.append(
                "  stalling    " + ", ".join(f"{k} {n}" for k, n in sorted(r.stallers.items()))
            )
        lines += [
            f"  received    expected {expected_received(r)} (flood {sent.expected.received}"
            f" + legit {r.legit.sent}), counted {r.counted.get('received', '?')}",
            f"  dropped     expected {sum(sent.expected.drops.values())}, counted "
            f"{sum(drops.values())}: " + ", ".join(f"{k} {n}" for k, n in sorted(drops.items())),
            f"  kernel      {sent.kernel_drops} datagrams dropped (/proc/net/udp)"
            if r.label.startswith("udp")
            else f"  connections {r.counted.get('connections', '?')} accepted by the service",
            f"  RSS         {_mib(r.rss_before)} -> {_mib(r.rss_after)} MiB "
            f"({(r.rss_after - r.rss_before) / 1024:+.1f})",
            f"  legit       {r.legit.name}: {rounds.ok['during']} during, {rounds.ok['after']}"
            f" after, {rounds.failed} failed, slowest {rounds.slowest:.2f} s",
        ]
        lines += [f"  problem     {p}" for p in verdict.problems]
    for s in report.services:
        lines.append(
            f"== service {s.name}: RSS {_mib(s.rss_start)} -> {_mib(s.rss_settled)} MiB after "
            f"settling ({(s.rss_settled - s.rss_start) / 1024:+.1f}, bound "
            f"{RSS_BOUND_KIB // 1024}) {'ok' if rss_ok(s) else 'OVER'}; exit code {s.exit_code}"
        )
    return "\n".join(lines)


@click.command(
    name="flood",
    help="Start the referee box, the teamserver and the simulator as processes (one after "
    "another, on loopback) and flood each listening socket with hostile frames: random, "
    "truncated, oversized, bit-flipped, of unexpected or unknown types, encrypted with the "
    "wrong key, plaintext on the keyed team channel; then stalling peers on TCP. A legitimate "
    "client keeps doing round trips on the same socket. Prints per socket what was sent, what "
    "the service counted (its transport stats), RSS and the client's round trips. Exit 1 if "
    "any socket fails.",
)
@click.option(
    "--frames",
    type=click.IntRange(min=1),
    default=100_000,
    show_default=True,
    help="Hostile frames per socket. Below about 20,000 a UDP flood may end before the "
    "legitimate client's first round trip during it, and that socket fails.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of every frame.")
@click.option(
    "--socket",
    "sockets",
    type=click.Choice([*SOCKETS, "all"]),
    multiple=True,
    default=("all",),
    show_default=True,
    help="Socket to flood (repeat); all by default.",
)
@click.option(
    "--stallers",
    type=click.IntRange(min=0),
    default=200,
    show_default=True,
    help="Stalling peers per TCP socket (silent, half a header, never reading), over the "
    "services' 128-connection cap.",
)
@click.option(
    "--stall-seconds",
    type=click.FloatRange(min=0),
    default=12.0,
    show_default=True,
    help="How long the stalling peers hold on (over the 10 s partial-frame timeout).",
)
@click.option(
    "--port-base",
    type=int,
    default=5540,
    show_default=True,
    help="Move every port by PORT_BASE - 4440 (refbox TCP at PORT_BASE + 4).",
)
@click.option(
    "--run-dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("runs/flood"),
    show_default=True,
    help="Folder for the services' logs.",
)
@click.option(
    "--round-timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=30.0,
    show_default=True,
    help="Seconds a legitimate round trip may go unanswered before it counts as failed "
    "(a liveness bound; the slowest answered one is printed).",
)
def flood(
    frames: int,
    seed: int,
    sockets: tuple[str, ...],
    stallers: int,
    stall_seconds: float,
    port_base: int,
    run_dir: Path,
    round_timeout: float,
) -> None:
    chosen = SOCKETS if "all" in sockets else tuple(s for s in SOCKETS if s in sockets)
    settings = FloodSettings(
        run_dir=run_dir, frames=frames, seed=seed, sockets=chosen, port_base=port_base,
        stallers=stallers, stall_seconds=stall_seconds, round_timeout=round_timeout,
    )  # fmt: skip
    shown: dict[str, int] = {}

    def progress(name: str, done: int, total: int) -> None:
        if total == 0:
            click.echo(name, err=True)
            return
        tenth = done * 10 // total
        if shown.get(name, -1) < tenth:
            shown[name] = tenth
            click.echo(f"{name}: {done}/{total} frames", err=True)

    start = time.monotonic()
    report = asyncio.run(run_flood(settings, progress))
    click.echo(table(report))
    click.echo(f"total {time.monotonic() - start:.0f} s")
    sys.exit(0 if all_ok(report) else 1)
