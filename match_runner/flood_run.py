"""``rcll flood``'s run: start each service as a process, flood its listening sockets one by
one while its legitimate clients go on, and collect what it counted and how its RSS moved.

Services run one at a time, on loopback, with all ports moved by ``port_base``: the referee
box (TCP and its three UDP channels), the teamserver (robot port and public channel), the
simulator (robot port).
Each writes ``transport stats`` lines to its JSON log (every second here, and a last one per
socket at shutdown); the counts compared are the last lines, written after SIGTERM.
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import signal
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from match_runner.flood import FrameMaker, Prediction
from match_runner.flood_legit import (
    Legit,
    Referee,
    Robot,
    RobotInfoWatch,
    SimRobot,
    TeamRobot,
    TeamserverReferee,
)
from match_runner.flood_probe import rss_kib, transport_stats
from match_runner.flood_send import Sent, expected_stall_drops, flood_tcp, flood_udp, stall
from match_runner.processes import Child, python_module
from match_runner.sim_env import Ports, start_child
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher
from wireformat.transport import BroadcastPeer
from wireformat.transport.report import INTERVAL_VARIABLE

HOST = "127.0.0.1"
KEY = "randomkey"  # the referee box's default key of Carologistics
MAX_CONNECTIONS = 128  # every stream server's default StreamLimits.max_connections

#: valid frames each service must ignore on that socket (never one that changes the game,
#: registers a robot or takes over the legitimate client's robot number)
_REFBOX_IGNORES = [
    "llsf_msgs.GameState", "llsf_msgs.RobotInfo", "llsf_msgs.MachineInfo",
    "llsf_msgs.VersionInfo", "llsf_msgs.OrderInfo", "llsf_msgs.ExplorationInfo",
    "rcll_sim.SimSensorFrame", "rcll_team.TeamLinkAck",
]  # fmt: skip
UNEXPECTED = {
    "refbox-tcp": _REFBOX_IGNORES,
    # a control message over UDP is ignored by the refbox (TCP only)
    "refbox-udp": [*_REFBOX_IGNORES, "llsf_msgs.SetGameState", "llsf_msgs.SetTeamName"],
    # never a GameState: on the public channel that is the referee box's word (no
    # authentication in the protocol), which the teamserver must follow
    "teamserver-public": [
        "llsf_msgs.RobotInfo", "llsf_msgs.VersionInfo", "llsf_msgs.BeaconSignal",
        "llsf_msgs.OrderInfo", "llsf_msgs.SetGameState", "rcll_sim.SimSensorFrame",
    ],
    "teamserver-robots": [
        "llsf_msgs.GameState", "llsf_msgs.MachineInfo", "rcll_team.PrsTask",
        "rcll_team.ZoneObservation", "rcll_team.TeamLinkAck", "rcll_sim.SimRobotHello",
    ],
    "simulator-robots": [
        "rcll_sim.SimDriveCommand", "rcll_sim.SimGripperCommand", "rcll_sim.SimTickAck",
        "rcll_sim.SimCameraRequest", "llsf_msgs.GameState", "llsf_msgs.BeaconSignal",
    ],
}  # fmt: skip
SOCKETS = (
    "refbox-tcp",
    "refbox-public",
    "refbox-cyan",
    "refbox-magenta",
    "teamserver-robots",
    "teamserver-public",
    "simulator-robots",
)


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
    round_timeout: float = 5.0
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
class ServiceResult:
    name: str
    rss_start: int = 0
    rss_settled: int = 0
    exit_code: int | None = None
    log_path: Path | None = None


@dataclass
class FloodReport:
    sockets: list[SocketResult] = field(default_factory=list)
    services: list[ServiceResult] = field(default_factory=list)


Progress = Callable[[str, int, int], None]


@dataclass
class _Target:
    name: str
    kind: str  # "tcp" / "udp"
    port: int
    legit: Legit
    maker: FrameMaker
    codec: MessageCodec = field(default_factory=MessageCodec)


class _Service:
    """One service process and its targets."""

    def __init__(self, name: str, args: list[str], ready: str, run_dir: Path) -> None:
        self.log = run_dir / f"{name}.log.jsonl"
        self.log.unlink(missing_ok=True)  # the log appends: only this run's lines count
        self.child = Child(
            name, [*args, "--log-file", str(self.log)], run_dir / f"{name}.out",
            env={INTERVAL_VARIABLE: "1"},
        )  # fmt: skip
        self.ready = ready
        self.result = ServiceResult(name, log_path=self.log)

    @property
    def pid(self) -> int:
        assert self.child.process is not None
        return self.child.process.pid

    async def start(self, timeout: float, ports: Ports) -> None:
        await start_child(self.child, self.log, self.ready, timeout, ports)

    async def stop(self, timeout: float) -> None:
        """SIGTERM, as a supervisor would: the service must exit 0 and flush its counters."""
        process = self.child.process
        if process is not None and process.returncode is None:
            process.send_signal(signal.SIGTERM)
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(process.wait(), timeout)
        self.result.exit_code = await self.child.stop(timeout)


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
    service, targets, closers = await _prepare(name, settings, rng, ports)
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
    service: _Service, target: _Target, settings: FloodSettings, progress: Progress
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
        progress(f"{target.name}: {len(stallers.sockets)} stalling peers", 0, 0)
        await asyncio.sleep(settings.stall_seconds)
        stallers.close()
        result.sent.expected.add(
            expected_stall_drops(result.stallers, settings.stallers, MAX_CONNECTIONS - 1)
        )
    result.rss_after = rss_kib(service.pid)
    result.alive_after = service.child.running
    legit.rounds.phase = "after"
    # a few rounds after the flood, before the next socket's
    deadline = time.monotonic() + settings.round_timeout
    while legit.rounds.ok["after"] < 2 and time.monotonic() < deadline:
        await asyncio.sleep(0.05)
    return result


async def _prepare(
    name: str, settings: FloodSettings, rng: random.Random, ports: Ports
) -> tuple[_Service, dict[str, _Target], list[Callable[[], None]]]:
    timeout, run_dir = settings.round_timeout, settings.run_dir
    if name == "refbox":
        args = python_module(
            "refbox_emulator", "--seed", str(settings.seed), "--host", HOST,
            "--tcp-port", str(ports.refbox_tcp),
            "--public", f"{ports.public[0]}/{ports.public[1]}",
            "--cyan", f"{ports.cyan[0]}/{ports.cyan[1]}",
            "--magenta", f"{ports.magenta[0]}/{ports.magenta[1]}",
        )  # fmt: skip
        service = _Service("refbox", args, "refbox started", run_dir)
        # the robots listen where the refbox sends, before it starts (else ICMP errors)
        watch = RobotInfoWatch(HOST, *ports.public)
        cyan = BroadcastPeer(HOST, ports.cyan[1], ports.cyan[0], on_message=_ignore, bind_host=HOST)
        magenta = BroadcastPeer(
            HOST, ports.magenta[1], ports.magenta[0], on_message=_ignore, bind_host=HOST
        )
        for peer in (watch.peer, cyan, magenta):
            await peer.start()
        keyed = MessageCodec(crypto=CryptoSettings(KEY, Cipher.AES_128_CBC))
        udp = UNEXPECTED["refbox-udp"]
        targets = {
            "refbox-tcp": _Target(
                "refbox-tcp", "tcp", ports.refbox_tcp,
                Referee(HOST, ports.refbox_tcp, timeout),
                FrameMaker(_fork(rng), UNEXPECTED["refbox-tcp"], stream=True),
            ),
            "refbox-public": _Target(
                "refbox-public", "udp", ports.public[1],
                Robot(watch, watch.peer, 0, 1, timeout), FrameMaker(_fork(rng), udp),
            ),
            "refbox-cyan": _Target(
                "refbox-cyan", "udp", ports.cyan[1],
                Robot(watch, cyan, 0, 2, timeout, key=KEY),
                FrameMaker(_fork(rng), udp, key=KEY), keyed,
            ),
            "refbox-magenta": _Target(
                "refbox-magenta", "udp", ports.magenta[1],
                Robot(watch, magenta, 1, 3, timeout), FrameMaker(_fork(rng), udp),
            ),
        }  # fmt: skip
        return service, targets, [watch.peer.close, cyan.close, magenta.close]
    if name == "teamserver":
        d = settings.port_base - 4440
        args = python_module(
            "teamserver", "--robot-port", str(ports.teamservers[0]), "--new-match",
            "--public", f"{4445 + d}/{4444 + d}", "--team", f"{4446 + d}/{4441 + d}",
            "--store-url", f"sqlite+aiosqlite:///{run_dir / 'teamserver.sqlite'}",
        )  # fmt: skip
        service = _Service("teamserver", args, "teamserver ready", run_dir)
        port = ports.teamservers[0]
        robot = TeamRobot(HOST, port, timeout)
        # the referee box's public peer: listens where the teamserver sends its beacons
        refbox = BroadcastPeer(HOST, 4444 + d, 4445 + d, on_message=_ignore, bind_host=HOST)
        await refbox.start()
        targets = {
            "teamserver-robots": _Target(
                "teamserver-robots", "tcp", port, robot,
                FrameMaker(_fork(rng), UNEXPECTED["teamserver-robots"], stream=True),
            ),
            "teamserver-public": _Target(
                "teamserver-public", "udp", 4444 + d,
                TeamserverReferee(refbox, robot, timeout),
                FrameMaker(_fork(rng), UNEXPECTED["teamserver-public"]),
            ),
        }  # fmt: skip
        return service, targets, [refbox.close]
    args = python_module(
        "physics_sim", "--no-refbox", "--robot-port", str(ports.robots), "--seed", "0"
    )
    service = _Service("simulator", args, "simulator started", run_dir)
    targets = {
        "simulator-robots": _Target(
            "simulator-robots", "tcp", ports.robots, SimRobot(HOST, ports.robots, timeout),
            FrameMaker(_fork(rng), UNEXPECTED["simulator-robots"], stream=True),
        )
    }  # fmt: skip
    return service, targets, []


def _fork(rng: random.Random) -> random.Random:
    return random.Random(rng.getrandbits(64))


def _ignore(_received: object) -> None:
    pass
