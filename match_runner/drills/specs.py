"""The drills ``rcll drill`` knows: each a fault and the bound its recovery must keep."""

from __future__ import annotations

from dataclasses import dataclass

from match_runner.drills.faults import Crash, Delay, Fault, LinkCut, Loss
from match_runner.match.settings import Color, Phase


@dataclass(frozen=True)
class DrillSpec:
    name: str
    what: str
    fault: Fault
    #: the bound on its recovery (game seconds), as the drill's acceptance states it
    recovery_bound: float | None
    #: the team that suffers it (the drills play one team, cyan)
    color: Color = "cyan"

    @property
    def phase(self) -> Phase:
        """The last phase its match must play."""
        if isinstance(self.fault, Crash | LinkCut):
            return self.fault.phase
        if isinstance(self.fault, Delay):
            return "exploration"
        return "production"  # a lossy channel: exploration and the production's prepares


#: the drills by name
DRILLS: dict[str, DrillSpec] = {
    spec.name: spec
    for spec in (
        DrillSpec(
            "robot-crash",
            "a robot agent killed mid-exploration: its task is re-queued, the team still reports "
            "all six machines, the restarted agent re-joins and gets work",
            Crash("agent-cyan-1", "exploration", at=40.0, restart_after=30.0),
            recovery_bound=3.0,
        ),
        DrillSpec(
            "robot-crash-production",
            "a robot agent killed mid-production: its task is re-queued, the restarted agent "
            "re-joins and gets work",
            Crash("agent-cyan-1", "production", at=60.0, restart_after=30.0),
            recovery_bound=3.0,
        ),
        DrillSpec(
            "teamserver-crash",
            "the teamserver killed mid-exploration and restarted on its store: it resumes, its "
            "clock goes on, no machine is reported twice, no product prepared twice, robots "
            "re-attach within 5 s (wall) of it being ready",
            Crash("teamserver-cyan", "exploration", at=60.0, restart_after=0.0),
            recovery_bound=5.0,
        ),
        DrillSpec(
            "lossy-channel",
            "20 % of the UDP datagrams dropped each way between referee box and team: exploration "
            "still completes and every prepare takes effect",
            Loss(drop=0.2, seed=1),
            recovery_bound=None,
        ),
        DrillSpec(
            "refbox-restart",
            "the referee-box emulator killed mid-exploration and started again with its command "
            "line (a new game: PRE_GAME, no memory), which cuts the simulator's and the referee's "
            "TCP links: each link is back, and the team's robots are seen again, within 5 s (wall) "
            "of it listening; the referee restores the names, the state and the phase; nothing "
            "else crashes; the team's reports score again in the new game",
            Crash("refbox", "exploration", at=40.0, restart_after=0.0),
            recovery_bound=5.0,
        ),
        DrillSpec(
            "slow-robot-link",
            "robot 1's TCP link to the teamserver delayed 200 ms each way, the whole match: the "
            "robot still gets and finishes tasks throughout, late results are handled as designed "
            "(a robot silent for the robot timeout is lost and its task re-queued; its late result "
            "ignored), exploration still completes",
            Delay("agent-cyan-1", delay=0.2),
            recovery_bound=None,
        ),
        DrillSpec(
            "refbox-link-loss",
            "the simulator's TCP link to the referee box cut mid-exploration for 3 s (wall), the "
            "referee box up: the simulator notices, reconnects within 5 s (wall) of the link being "
            "possible again, the game goes on, nothing crashes, exploration completes",
            LinkCut("exploration", at=40.0, down_for=3.0),
            recovery_bound=5.0,
        ),
    )
}
