"""``rcll flood``'s run: start each service as a process, flood its listening sockets one by
one while its legitimate clients go on, and collect what it counted and how its RSS moved.

Services run one at a time, on loopback, with all ports moved by ``port_base``: the referee
box (TCP and its three UDP channels), the teamserver (robot port and public channel), the
simulator (robot port). Each writes ``transport stats`` lines to its JSON log (every second
here, and a last one per socket at shutdown); the counts compared are the last lines, written
after SIGTERM.
"""

from __future__ import annotations

import asyncio
import random
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from match_runner.flood.frames import Prediction
from match_runner.flood.legit import Legit
from match_runner.flood.probe import rss_kib, transport_stats
from match_runner.flood.send import Sent, expected_stall_drops, flood_tcp, flood_udp, stall
from match_runner.flood.services import (
    HOST,
    SOCKETS,
    Service,
    ServiceResult,
    Target,
    prepare,
)
from match_runner.processes.ports import Ports

MAX_CONNECTIONS = 128  # every stream server's default StreamLimits.max_connections


@dataclass(frozen=True)
class FloodSettings:
    run_dir: Path
    frames: int = 100_000
    seed: int = 0
    sockets: tuple[str, ...] = SOCKETS
    port_base: int = 5540
    stallers: int = 200
    stall_seconds: float = 12.0  # over the 10 s partial-frame timeout of every stream server
    settle: float = 3.0
    round_timeout: float = 30.0
    startup_timeout: float = 30.0


@dataclass
class SocketResult:
    """One flooded socket: what went in, what its service counted, what the client saw."""

    socket: str
    service: str
    label: str
    sent: Sent
    legit: Legit
    expected: Prediction = field(default_factory=Prediction)
    counted: dict[str, Any] = field(default_factory=dict)
    stallers: Counter[str] = field(default_factory=Counter)
    rss_before: int = 0
    rss_after: int = 0
    alive_after: bool = False


@dataclass
class FloodReport:
    sockets: list[SocketResult] = field(default_factory=list)
    services: list[ServiceResult] = field(default_factory=list)


Progress = Callable[[str, int, int], None]


async def run_flood(settings: FloodSettings, progress: Progress) -> FloodReport:
    report = FloodReport()
    settings.run_dir.mkdir(parents=True, exist_ok=True)
    rng = random.Random(settings.seed)
    groups = {
        "refbox": [s for s in settings.sockets if s.startswith("refbox")],
        "teamserver": [s for s in settings.sockets if s.startswith("teamserver")],
        "simulator": [s for s in settings.sockets if s.startswith("simulator")],
    }
    for name, sockets in groups.items():
        if sockets:
            await _run_service(name, sockets, settings, rng, report, progress)
    return report


async def _run_service(
    name: str,
    sockets: list[str],
    settings: FloodSettings,
    rng: random.Random,
    report: FloodReport,
    progress: Progress,
) -> None:
    ports = Ports.offset(settings.port_base)
    service, targets, closers = await prepare(
        name, rng, ports, settings.seed, settings.run_dir, settings.round_timeout
    )
    try:
        await service.start(settings.startup_timeout, ports)
        for target in targets.values():
            await target.legit.start()
        await asyncio.sleep(1.0)
        service.result.rss_start = rss_kib(service.pid)
        for socket_name in sockets:
            target = targets[socket_name]
            result = await _flood_one(service, target, settings, progress)
            report.sockets.append(result)
        await asyncio.sleep(settings.settle)
        service.result.rss_settled = rss_kib(service.pid)
    finally:
        try:
            for target in targets.values():
                await target.legit.stop()
        finally:
            await service.stop(10.0)
            for close in closers:
                close()
    final = transport_stats(service.log, final_only=True)
    for result in report.sockets:
        if result.service == name:
            result.counted = final.get(result.label, {})
    report.services.append(service.result)


async def _flood_one(
    service: Service, target: Target, settings: FloodSettings, progress: Progress
) -> SocketResult:
    legit = target.legit
    label = f"{target.kind}:{target.port}"
    result = SocketResult(target.name, service.child.name, label, Sent(), legit)
    result.rss_before = rss_kib(service.pid)
    legit.rounds.phase = "during"

    def step(done: int) -> None:
        progress(target.name, done, settings.frames)

    if target.kind == "udp":
        result.sent = await flood_udp(
            target.maker, target.codec, HOST, target.port, settings.frames, step
        )
    else:
        result.sent = await flood_tcp(target.maker, HOST, target.port, settings.frames, step)
        stallers = await stall(HOST, target.port, settings.stallers)
        result.stallers = stallers.counts
        # those that connected (a connect the kernel did not complete in time is none)
        expected = expected_stall_drops(stallers.kinds, MAX_CONNECTIONS - 1)
        progress(f"{target.name}: {len(stallers.sockets)} stalling peers", 0, 0)
        await asyncio.sleep(settings.stall_seconds)
        stallers.close()
        result.sent.expected.add(expected)
    result.rss_after = rss_kib(service.pid)
    result.alive_after = service.child.running
    legit.rounds.phase = "after"
    # a few rounds after the flood, before the next socket's
    deadline = time.monotonic() + settings.round_timeout
    while legit.rounds.ok["after"] < 2 and time.monotonic() < deadline:
        await asyncio.sleep(0.05)
    return result
