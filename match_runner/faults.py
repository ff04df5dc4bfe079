"""What the robustness drills do to a match: crash a process (and start it again), or make the
referee box's UDP channels lossy with relays between it and the team. Each fault is plain data;
``CrashHook`` acts on a running ``Match`` (one of its hooks); ``LossyChannels`` starts the relays
and gives the ports the referee box and the team programs then use.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from match_runner.match import Match
from match_runner.match_settings import Phase
from match_runner.relay import LossPolicy, RelayStats, UdpRelay
from match_runner.sim_env import Ports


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


Fault = Crash | Loss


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


#: relay ports sit above the ports of one environment (``Ports.offset`` uses base+1 .. base+21)
RELAY_OFFSET = 30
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
