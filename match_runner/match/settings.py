"""What a match is made of: the field (seed or fixture), the clock, the phases to play, and one
``TeamEntry`` per team (its name, key, scheduler and parameters, robots)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from match_runner.processes.ports import LOOPBACK_BROADCAST, Ports

Color = Literal["cyan", "magenta"]
Phase = Literal["exploration", "production"]
PHASES: tuple[Phase, ...] = ("exploration", "production")


@dataclass(frozen=True)
class TeamEntry:
    """One team of a match and how it plays."""

    name: str
    color: Color
    key: str = "randomkey"
    robots: int = 3
    scheduler: Literal["exploration", "random"] = "exploration"
    k: float = 0.5
    o_min: float = 25.0

    def robot_names(self) -> list[str]:
        """The names the runner gives this team's agent processes (``agent-cyan-1`` ...)."""
        return [f"agent-{self.color}-{n}" for n in range(1, self.robots + 1)]


@dataclass(frozen=True)
class MatchSettings:
    """Everything ``rcll match`` needs; the defaults play a full two-team match."""

    run_dir: Path
    teams: tuple[TeamEntry, ...] = (
        TeamEntry("Carologistics", "cyan"),
        TeamEntry("GRIPS", "magenta", key="grips-key"),
    )
    seed: int = 0
    fixture: Path | None = None
    speed: float = 1.0  # game seconds per wall second; 0: as fast as possible
    lockstep: bool = False
    phases: tuple[Phase, ...] = PHASES
    exploration_time: float | None = None
    """Game seconds after which the referee ends exploration (None: the rules' 240 s)."""
    production_time: float | None = None
    """Game seconds after which the referee ends production (None: the rules' 900 s and any
    overtime)."""
    end_after_deliveries: int | None = None
    """The referee ends the game once the teams delivered this many products together."""
    ports: Ports = field(default_factory=Ports)
    agent_module: str = "robot_agent"
    """The robot program, run as ``python -m MODULE`` with the agent command-line contract."""
    processing_time_scale: float = 1.0
    startup_timeout: float = 60.0
    """Wall seconds each start step may take (children listening, robots attached)."""
    attach_timeout: float | None = None
    """Wall seconds for every robot to attach to its teamserver (None: ``startup_timeout``)."""
    log_level: str = "info"
    refbox: tuple[str, int] | None = None
    """An external referee box's TCP (host, port): the runner starts no emulator and speaks to
    it only as a referee does (None: the runner starts the emulator)."""
    referee_only: bool = False
    """With ``refbox``: start nothing, only play the referee; the simulator, teamservers and
    agents run already (e.g. compose services) and write their logs into ``run_dir``."""
    refbox_report: Path | None = None
    """With ``refbox``: the referee box's JSON game report (our emulator's ``--report``) to
    build the summary from; None: the summary is what the runner saw over TCP."""
    udp_host: str = LOOPBACK_BROADCAST
    """Where the team programs send the referee box's UDP channels (and, with the emulator,
    where it sends them): a broadcast address, so that every program of a team hears it."""
    refbox_behaviour: Literal["emulator", "real-2016-1"] = "emulator"
    """How the emulator behaves (its ``--behave``): its own timing, or as the real 2016-1
    refbox where a team can tell. Without an emulator (``refbox``) it must stay "emulator"."""
    emulator_ports: Ports | None = None
    """The emulator's own UDP ports when they differ from what the teams use (``ports``): a
    drill's loss relays sit in between (None: the same)."""

    def __post_init__(self) -> None:
        colors = [t.color for t in self.teams]
        if not 1 <= len(self.teams) <= 2 or len(set(colors)) != len(colors):
            raise ValueError("a match has one or two teams of different colours")
        if len({t.name for t in self.teams}) != len(self.teams):
            raise ValueError("the two teams need different names")
        if not self.phases or any(p not in PHASES for p in self.phases):
            raise ValueError(f"phases are a non-empty selection of {PHASES}")
        if any(t.robots < 0 for t in self.teams):
            raise ValueError("robots per team must be 0 or more")
        if self.refbox is None and (self.referee_only or self.refbox_report is not None):
            raise ValueError("--referee-only and --refbox-report need --refbox HOST:PORT")
        if self.refbox is not None and self.refbox_behaviour != "emulator":
            raise ValueError("--refbox-behaviour is the emulator's; --refbox plays a real one")
        if self.refbox is not None and self.refbox[1] != self.ports.refbox_tcp:
            raise ValueError("an external referee box's port is ports.refbox_tcp as well")

    def refbox_address(self) -> str:
        """HOST:PORT of the referee box the runner plays the referee at."""
        host, port = self.refbox or ("127.0.0.1", self.ports.refbox_tcp)
        return f"{host}:{port}"

    @property
    def robots(self) -> int:
        """Agents in the whole match."""
        return sum(t.robots for t in self.teams)

    def team(self, color: Color) -> TeamEntry | None:
        """The team playing ``color``, if any."""
        return next((t for t in self.teams if t.color == color), None)

    def clock(self) -> str:
        """The clock mode in words."""
        if self.lockstep:
            return "lockstep"
        return "as fast as possible" if self.speed == 0 else f"{self.speed:g}x real time"
