"""What the robustness drills do to a match: crash a process (and start it again), make the
referee box's UDP channels lossy with relays between it and the team, or slow one robot's TCP
link with a delay proxy. Each fault is plain data; ``CrashHook`` (and ``RefboxCrashHook``) act
on a running ``Match`` (one of its hooks); ``LossyChannels`` starts the relays and gives the
ports the referee box and the team programs then use; ``SlowLinks`` starts the delay proxy and
points the robot's agent at it.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

from match_runner.drills.relay import LossPolicy, RelayStats, TcpDelayProxy, UdpRelay
from match_runner.match.match import Match
from match_runner.match.settings import Phase
from match_runner.processes.ports import Ports


@dataclass(frozen=True)
class Crash:
    """Kill ``target`` (a child's name) with SIGKILL once ``phase`` has run ``at`` game seconds;
    start it again ``restart_after`` game seconds later (None: never)."""

    target: str
    phase: Phase
    at: float
    restart_after: float | None = None

    def describe(self) -> str:
        again = "" if self.restart_after is None else f", restarted {self.restart_after:g} s later"
        return f"SIGKILL {self.target} at {self.phase} +{self.at:g} s{again}"


@dataclass(frozen=True)
class Loss:
    """Drop ``drop`` of the datagrams in each direction between the referee box and the team
    (public and team channels), seeded, for the whole match."""

    drop: float = 0.2
    seed: int = 1

    def describe(self) -> str:
        return f"{self.drop:.0%} of the UDP datagrams dropped each way (seed {self.seed})"


@dataclass(frozen=True)
class Delay:
    """Delay every chunk on ``target``'s (an agent's) TCP link to its teamserver by ``delay``
    wall seconds in each direction, for the whole match (a delay proxy in between)."""

    target: str
    delay: float = 0.2

    def describe(self) -> str:
        return f"{self.target}'s teamserver link delayed {self.delay * 1000:g} ms each way"


@dataclass(frozen=True)
class LinkCut:
    """Cut the simulator's TCP link to the referee box (a proxy in between, the referee box
    itself stays up) once ``phase`` has run ``at`` game seconds, for ``down_for`` wall seconds:
    the connection is closed and reconnects are refused, then it listens again."""

    phase: Phase
    at: float
    down_for: float = 3.0

    def describe(self) -> str:
        return f"simulator's refbox link cut at {self.phase} +{self.at:g} s for {self.down_for:g} s"


Fault = Crash | Loss | Delay | LinkCut


@dataclass
class CrashHook:
    """Injects one ``Crash`` into a running match; records the game times it acted at."""

    fault: Crash
    phase_started: float | None = None
    crashed_at: float | None = None
    restarted_at: float | None = None
    #: wall times (``time.time()``) of the same, to find what the processes logged after them
    crashed_wall: float | None = None
    restarted_wall: float | None = None

    async def poll(self, match: Match) -> None:
        view, f = match.referee.view, self.fault
        if view.phase != f.phase.upper() or view.state != "RUNNING":
            return
        if self.phase_started is None:
            self.phase_started = view.game_time
        since = view.game_time - self.phase_started
        if self.crashed_at is None and since >= f.at:
            self.crashed_wall = time.time()
            await match.crash(f.target)
            self.crashed_at = view.game_time
        elif (
            self.crashed_at is not None
            and self.restarted_at is None
            and f.restart_after is not None
            and view.game_time >= self.crashed_at + f.restart_after
        ):
            self.restarted_wall = time.time()
            await match.restart(f.target)
            self.restarted_at = view.game_time


@dataclass
class RefboxCrashHook(CrashHook):
    """A ``CrashHook`` on the referee box (``refbox``) that also notes what the referee saw:
    the team's points and reports when it was killed (the old game's, lost with it), and the
    wall time at which the restarted referee box listed all of the team's robots again (their
    beacons)."""

    color: str = "cyan"
    robots: int = 0
    points_at_crash: int | None = None
    robots_back_wall: float | None = None
    #: the team's machines the old referee box had a report of: name -> (zone, type) state
    reports_at_crash: dict[str, tuple[int, int]] = field(default_factory=dict)

    async def poll(self, match: Match) -> None:
        if self.crashed_at is None:
            view = match.referee.view
            self.points_at_crash = view.points.get(self.color)
            self.reports_at_crash = {
                name: (zone, kind)
                for name, (color, zone, kind) in view.reports.items()
                if color == self.color and (zone or kind)
            }
        await super().poll(match)
        if self.restarted_wall is not None and self.robots_back_wall is None:
            # the referee clears its list of robots when it reconnects (to the new referee box:
            # a connect after the restart; until then the list may be the old one's)
            referee = match.referee
            again = any(t >= self.restarted_wall for t in referee.connects)
            seen = [n for (c, n), _ in referee.view.robots.items() if c == self.color]
            if again and referee.connected and len(seen) >= self.robots:
                self.robots_back_wall = time.time()


@dataclass
class LinkCutHook:
    """Injects one ``LinkCut`` into a running match through ``proxy`` (the simulator's link to
    the referee box runs through it); records the game time at the cut (the referee's view)
    and the wall times of the cut and of the proxy listening again, and the game time seen last
    (the game must go on after the link is back)."""

    fault: LinkCut
    proxy: TcpDelayProxy
    phase_started: float | None = None
    crashed_at: float | None = None  # the game time of the cut (named as a crash's)
    restarted_at: float | None = None
    cut_wall: float | None = None
    resumed_wall: float | None = None
    last_game_time: float | None = None

    async def poll(self, match: Match) -> None:
        view, f = match.referee.view, self.fault
        if self.resumed_wall is not None:
            self.last_game_time = view.game_time
        if view.phase != f.phase.upper() or view.state != "RUNNING":
            return
        if self.phase_started is None:
            self.phase_started = view.game_time
        if self.cut_wall is None and view.game_time - self.phase_started >= f.at:
            self.cut_wall = time.time()
            await self.proxy.cut()
            self.crashed_at = view.game_time
        elif (
            self.cut_wall is not None
            and self.resumed_wall is None
            and time.time() >= self.cut_wall + f.down_for
        ):
            await self.proxy.start()
            self.resumed_wall = time.time()
            self.restarted_at = view.game_time

    def apply(self, match: Match) -> None:
        """The simulator's ``--refbox`` becomes the proxy."""
        sim = match.child("simulator")
        at = sim.args.index("--refbox") + 1
        host = sim.args[at].rsplit(":", 1)[0]
        sim.args[at] = f"{host}:{self.proxy.listen[1]}"


def refbox_link_proxy(ports: Ports) -> TcpDelayProxy:
    """The proxy between the simulator and the referee box (no delay), at base + 37."""
    listen = ports.refbox_tcp - 4 + PROXY_OFFSET + 1
    return TcpDelayProxy(("127.0.0.1", listen), ("127.0.0.1", ports.refbox_tcp), 0.0)


#: relay ports sit above the ports of one environment (``Ports.offset`` uses base+1 .. base+21)
RELAY_OFFSET = 30
#: the delay proxies' ports, above the lossy channels' six relays
PROXY_OFFSET = RELAY_OFFSET + 6
CHANNELS = ("public", "cyan", "magenta")


class LossyChannels:
    """Two relays per channel: the referee box sends to one, which forwards to the team's
    broadcast address and port; the team programs send to the other, which forwards to the
    referee box's receive port. ``emulator_ports`` and ``team_ports`` are what each side uses."""

    def __init__(self, ports: Ports, udp_host: str, loss: Loss) -> None:
        base = ports.refbox_tcp - 4 + RELAY_OFFSET
        emulator: dict[str, tuple[int, int]] = {}
        team: dict[str, tuple[int, int]] = {}
        self.relays: dict[str, UdpRelay] = {}
        for i, name in enumerate(CHANNELS):
            send, recv = getattr(ports, name)
            to_team, to_refbox = base + 2 * i, base + 2 * i + 1
            emulator[name] = (to_team, recv)
            team[name] = (send, to_refbox)
            # each bound to every address: a broadcast to the loopback's reaches only those
            self.relays[f"{name} to team"] = UdpRelay(
                ("0.0.0.0", to_team), (udp_host, send), LossPolicy(loss.drop, loss.seed + 2 * i)
            )
            self.relays[f"{name} to refbox"] = UdpRelay(
                ("0.0.0.0", to_refbox), ("127.0.0.1", recv),
                LossPolicy(loss.drop, loss.seed + 2 * i + 1),
            )  # fmt: skip
        self.emulator_ports = dataclasses.replace(
            ports, public=emulator["public"], cyan=emulator["cyan"], magenta=emulator["magenta"]
        )
        self.team_ports = dataclasses.replace(
            ports, public=team["public"], cyan=team["cyan"], magenta=team["magenta"]
        )

    async def start(self) -> None:
        for relay in self.relays.values():
            await relay.start()

    def close(self) -> None:
        for relay in self.relays.values():
            relay.close()

    def stats(self) -> dict[str, RelayStats]:
        return {name: relay.stats for name, relay in self.relays.items()}


class SlowLinks:
    """A delay proxy on the robot's link to its teamserver: it listens at base + 36 and forwards
    to the teamserver's robot port; ``apply`` points the robot's agent at it."""

    def __init__(self, ports: Ports, delay: Delay) -> None:
        self.fault = delay
        _, color, _ = delay.target.split("-")
        target = ports.teamservers[0 if color == "cyan" else 1]
        listen = ports.refbox_tcp - 4 + PROXY_OFFSET
        self.proxy = TcpDelayProxy(("127.0.0.1", listen), ("127.0.0.1", target), delay.delay)

    def apply(self, match: Match) -> None:
        """The agent's ``--teamserver`` becomes the proxy."""
        agent = match.child(self.fault.target)
        at = agent.args.index("--teamserver") + 1
        host = agent.args[at].rsplit(":", 1)[0]
        agent.args[at] = f"{host}:{self.proxy.listen[1]}"

    async def start(self) -> None:
        await self.proxy.start()

    async def close(self) -> None:
        await self.proxy.close()
