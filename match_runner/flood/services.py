"""The services ``rcll flood`` runs, their sockets, and the legitimate client of each.

Which valid frames each socket must ignore (``UNEXPECTED``: never one that changes the game,
registers a robot or takes over the legitimate client's robot number), how each service is
started (its command line, the log line that says it listens) and stopped (SIGTERM, exit 0).
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import signal
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from match_runner.flood.frames import FrameMaker
from match_runner.flood.legit import (
    Legit,
    Referee,
    Robot,
    RobotInfoWatch,
    SimRobot,
    TeamRobot,
    TeamserverReferee,
)
from match_runner.processes.child import Child, python_module, start_child
from match_runner.processes.ports import Ports
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher
from wireformat.transport import BroadcastPeer
from wireformat.transport.report import INTERVAL_VARIABLE

HOST = "127.0.0.1"
KEY = "randomkey"  # the referee box's default key of Carologistics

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


@dataclass
class ServiceResult:
    name: str
    rss_start: int = 0
    rss_settled: int = 0
    exit_code: int | None = None
    log_path: Path | None = None


@dataclass
class Target:
    """One socket to flood: where, its legitimate client, its frames and the codec that
    predicts what the service makes of them."""

    name: str
    kind: str  # "tcp" / "udp"
    port: int
    legit: Legit
    maker: FrameMaker
    codec: MessageCodec = field(default_factory=MessageCodec)


class Service:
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


async def prepare(
    name: str, rng: random.Random, ports: Ports, seed: int, run_dir: Path, timeout: float
) -> tuple[Service, dict[str, Target], list[Callable[[], None]]]:
    """The service ``name``'s process (not started) and its sockets' targets; the UDP peers
    of its legitimate clients are bound already (closed by the returned closers)."""
    if name == "refbox":
        args = python_module(
            "refbox_emulator", "--seed", str(seed), "--host", HOST,
            "--tcp-port", str(ports.refbox_tcp),
            "--public", f"{ports.public[0]}/{ports.public[1]}",
            "--cyan", f"{ports.cyan[0]}/{ports.cyan[1]}",
            "--magenta", f"{ports.magenta[0]}/{ports.magenta[1]}",
        )  # fmt: skip
        service = Service("refbox", args, "refbox started", run_dir)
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
            "refbox-tcp": Target(
                "refbox-tcp", "tcp", ports.refbox_tcp,
                Referee(HOST, ports.refbox_tcp, timeout),
                FrameMaker(_fork(rng), UNEXPECTED["refbox-tcp"], stream=True),
            ),
            "refbox-public": Target(
                "refbox-public", "udp", ports.public[1],
                Robot(watch, watch.peer, 0, 1, timeout), FrameMaker(_fork(rng), udp),
            ),
            "refbox-cyan": Target(
                "refbox-cyan", "udp", ports.cyan[1],
                Robot(watch, cyan, 0, 2, timeout, key=KEY),
                FrameMaker(_fork(rng), udp, key=KEY), keyed,
            ),
            "refbox-magenta": Target(
                "refbox-magenta", "udp", ports.magenta[1],
                Robot(watch, magenta, 1, 3, timeout), FrameMaker(_fork(rng), udp),
            ),
        }  # fmt: skip
        return service, targets, [watch.peer.close, cyan.close, magenta.close]
    if name == "teamserver":
        d = ports.refbox_tcp - 4444
        args = python_module(
            # plaintext team link (--key ''): the flood's frame model is the plaintext framing's;
            # the sealed link cuts a connection at its first bad frame (tests/teamserver/
            # test_team_link_auth.py)
            "teamserver", "--robot-port", str(ports.teamservers[0]), "--new-match", "--key", "",
            "--public", f"{4445 + d}/{4444 + d}", "--team", f"{4446 + d}/{4441 + d}",
            "--store-url", f"sqlite+aiosqlite:///{run_dir / 'teamserver.sqlite'}",
        )  # fmt: skip
        service = Service("teamserver", args, "teamserver ready", run_dir)
        port = ports.teamservers[0]
        robot = TeamRobot(HOST, port, timeout)
        # the referee box's public peer: listens where the teamserver sends its beacons
        refbox = BroadcastPeer(HOST, 4444 + d, 4445 + d, on_message=_ignore, bind_host=HOST)
        await refbox.start()
        targets = {
            "teamserver-robots": Target(
                "teamserver-robots", "tcp", port, robot,
                FrameMaker(_fork(rng), UNEXPECTED["teamserver-robots"], stream=True),
            ),
            "teamserver-public": Target(
                "teamserver-public", "udp", 4444 + d,
                TeamserverReferee(refbox, robot, timeout),
                FrameMaker(_fork(rng), UNEXPECTED["teamserver-public"]),
            ),
        }  # fmt: skip
        return service, targets, [refbox.close]
    args = python_module(
        "physics_sim", "--no-refbox", "--robot-port", str(ports.robots), "--seed", "0"
    )
    service = Service("simulator", args, "simulator started", run_dir)
    targets = {
        "simulator-robots": Target(
            "simulator-robots", "tcp", ports.robots, SimRobot(HOST, ports.robots, timeout),
            FrameMaker(_fork(rng), UNEXPECTED["simulator-robots"], stream=True),
        )
    }  # fmt: skip
    return service, targets, []


def _fork(rng: random.Random) -> random.Random:
    return random.Random(rng.getrandbits(64))


def _ignore(_received: object) -> None:
    pass
