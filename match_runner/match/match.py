"""A whole match as child processes on loopback: the referee-box emulator and the simulator
(``SimEnvironment``), one teamserver per team, one robot agent per robot. ``Match.play`` starts
them in order, each only once the one it needs is up (its own log says it listens; robots count
as up once their teamserver attached them), plays the referee's part over the referee box's TCP
port (team names, start, phase changes), follows the game and stops every process it started,
also when one of them dies or the caller is interrupted. The folder it leaves:

    refbox.out, refbox.log.jsonl, refbox-report.json     the referee box (console, log, report)
    simulator.out, simulator.log.jsonl, field.png        the simulator and its picture
    teamserver-<colour>.out/.log.jsonl/.sqlite           each teamserver and its store
    agent-<colour>-<n>.out/.log.jsonl                    each robot agent
    summary.json                                         points, criteria, orders, outcome

With ``settings.refbox`` (an external referee box, a real 2016-1 refbox) the emulator is not
started: the simulator follows that referee box, the referee names the teams there, and the
summary is what the referee saw over TCP (``observed_summary``). With ``referee_only`` as well
nothing is started: the referee plays against services that run already (docker-compose.yml).
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

from match_runner.match.commands import (
    agent_args,
    agent_program_missing,
    robot_server_port,
    store_path,
    teamserver_args,
)
from match_runner.match.hearing import HEARING_GAME_TIME, HEARING_WALL_TIME, deafness
from match_runner.match.observed_summary import observed_summary
from match_runner.match.progress import MatchProgress
from match_runner.match.settings import MatchSettings
from match_runner.match.sim_env import SimEnvironment, SimEnvSettings
from match_runner.match.summary import build_summary
from match_runner.match.team_logs import TeamLog
from match_runner.processes.child import Child, EnvironmentError_, start_child
from match_runner.processes.ports import PortInUse, check_free
from match_runner.referee.client import Referee

POLL = 0.25  # wall seconds between looks at the game and the children
STALL = 120.0  # wall seconds a running game's clock may stand still before the match fails
SETTLE = 10.0  # wall seconds to wait for the referee box's messages after game over
TIMED = ("EXPLORATION", "PRODUCTION")  # phases whose teams must hear their referee box
REPORT_WAIT = 10.0  # wall seconds to wait for an external emulator's game report


class MatchHook(Protocol):
    """Something that acts on a running match at each look at it (a drill's fault)."""

    async def poll(self, match: Match) -> None: ...


class MatchError(RuntimeError):
    """The match could not be played (a program is missing, would not start, or died)."""


class Match:
    """One match; ``await Match(settings).play()`` returns its summary."""

    def __init__(
        self,
        settings: MatchSettings,
        on_progress: Callable[[MatchProgress], None] | None = None,
        stop: asyncio.Event | None = None,
        hooks: Sequence[MatchHook] = (),
    ) -> None:
        self.settings = s = settings
        self.run_dir = s.run_dir
        self.env = None if s.referee_only else SimEnvironment(self._env_settings())
        starts = not s.referee_only
        self.teamservers = {
            t.color: Child(f"teamserver-{t.color}", teamserver_args(s, t), self._out(t.color))
            for t in s.teams
            if starts
        }
        self.agents = [
            Child(name, agent_args(s, t, n), s.run_dir / f"{name}.out")
            for t in s.teams
            for n, name in enumerate(t.robot_names(), start=1)
            if starts
        ]
        self.team_logs: dict[str, TeamLog] = {
            t.color: TeamLog(s.run_dir / f"teamserver-{t.color}.log.jsonl") for t in s.teams
        }
        host, port = s.refbox or ("127.0.0.1", s.ports.refbox_tcp)
        self.referee = Referee(host, port)
        self.progress = MatchProgress(s, self.referee.view, self.team_logs)
        self._on_progress = on_progress
        self._stop = stop or asyncio.Event()
        self._started = 0.0
        self._requested: str | None = None  # the phase change last asked of the referee box
        self.summary: dict[str, Any] | None = None
        self._hooks = tuple(hooks)
        #: children a hook (a drill's fault) stopped on purpose: not a reason to end the match
        self.down: set[str] = set()

    def _env_settings(self) -> SimEnvSettings:
        """The emulator and the simulator; with an external referee box, the simulator only,
        following it as a real refbox (the referee names the teams there)."""
        s = self.settings
        external = s.refbox is not None
        names = {} if external else {t.color: t.name for t in s.teams}
        return SimEnvSettings(
            run_dir=s.run_dir, seed=s.seed, fixture=s.fixture, speed=s.speed,
            lockstep=s.lockstep, expected_robots=s.robots, ports=s.emulator_ports or s.ports,
            cyan=names.get("cyan"), magenta=names.get("magenta"),
            team_keys=tuple((t.name, t.key) for t in s.teams),
            processing_time_scale=s.processing_time_scale, udp_host=s.udp_host,
            startup_timeout=s.startup_timeout, external_refbox=external,
            refbox_behaviour=s.refbox_behaviour,
            host=s.refbox[0] if s.refbox else "127.0.0.1",
        )  # fmt: skip

    def _out(self, color: str) -> Path:
        return self.run_dir / f"teamserver-{color}.out"

    @property
    def children(self) -> list[Child]:
        """Every process the match starts, in start order."""
        env: list[Child] = []
        if self.env is not None:
            own_refbox = [] if self.settings.refbox else [self.env.refbox]
            env = [*own_refbox, self.env.simulator]
        return [*env, *self.teamservers.values(), *self.agents]

    # -- the match -------------------------------------------------------------------------
    async def play(self) -> dict[str, Any]:
        """Start, play, stop; the summary (also written to summary.json). Raises
        ``MatchError`` when the match could not be played; the folder is left either way."""
        self._started = time.time()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        outcome: dict[str, Any] = {"played": False, "stopped_because": "not started"}
        try:
            await self._start()
            outcome["stopped_because"] = await self._follow()
            outcome["played"] = outcome["stopped_because"] == "game over"
        except (EnvironmentError_, MatchError, TimeoutError, OSError) as error:
            outcome["stopped_because"] = f"error: {error}"
            raise MatchError(str(error)) from None
        finally:
            summary = await self._stop_all(outcome)
        return summary

    async def _start(self) -> None:
        s = self.settings
        if s.refbox is not None:
            await self._meet_the_referee_box()
        if not s.referee_only:
            await self._start_processes()
        await self._wait_for_robots()
        if s.refbox is None:
            await self.referee.start(s.startup_timeout)
            # the emulator was given them at its start; kept for a restarted one's restore
            self.referee.wanted.names = {t.color: t.name for t in s.teams}
        else:  # the emulator was given the names at its start; an external one is named now
            for team in s.teams:
                self.referee.name_team(team.color, team.name)
        self.referee.start_game()
        self.referee.set_phase(s.phases[0])

    async def _meet_the_referee_box(self) -> None:
        """An external referee box must answer and not have played yet, before anything
        starts (a game it played already would mix into this match's points)."""
        await self.referee.start(self.settings.startup_timeout)
        await self.referee.first_game_state(self.settings.startup_timeout)
        view = self.referee.view
        if view.phase != "PRE_GAME":
            raise MatchError(
                f"the referee box at {self.referee.address} is in {view.phase} "
                f"({view.state}), not PRE_GAME: restart it for a new match"
            )

    async def _start_processes(self) -> None:
        s = self.settings
        assert self.env is not None  # not referee-only
        if s.robots:
            missing = agent_program_missing(s.agent_module)
            if missing:
                raise MatchError(f"{missing}; no match without robots (--robots 0 plays one)")
        try:
            check_free({robot_server_port(s.ports, t.color): t.color for t in s.teams})
        except PortInUse as error:
            raise MatchError(str(error)) from None
        await self.env.start()
        for color, child in self.teamservers.items():
            log = self.run_dir / f"teamserver-{color}.log.jsonl"
            await start_child(child, log, "teamserver ready", s.startup_timeout, s.ports)
        for agent in self.agents:
            await agent.start()

    async def _wait_for_robots(self) -> None:
        """Until every teamserver attached all its robots (they beacon on the team link)."""
        timeout = self.settings.attach_timeout or self.settings.startup_timeout
        deadline = time.monotonic() + timeout
        while True:
            self._check_children()
            missing = {
                t.color: sorted(
                    set(range(1, t.robots + 1)) - self.team_logs[t.color].poll().attached
                )
                for t in self.settings.teams
            }
            if not any(missing.values()):
                return
            if time.monotonic() > deadline:
                raise MatchError(
                    f"robots not attached to their teamserver after {timeout:g} s: "
                    f"{missing} (see agent-*.out)"
                )
            await asyncio.sleep(0.1)

    def child(self, name: str) -> Child:
        """The child process called ``name`` (``agent-cyan-1``, ``teamserver-cyan``, ...)."""
        for child in self.children:
            if child.name == name:
                return child
        raise KeyError(f"no process {name!r} in this match")

    async def crash(self, name: str) -> None:
        """SIGKILL a child as a crash would end it; the match goes on without it."""
        self.down.add(name)
        await self.child(name).kill()

    async def restart(self, name: str) -> None:
        """Start a crashed child again with its command line; a teamserver resumes its match
        from its store (without ``--new-match``)."""
        child = self.child(name)
        if name.startswith("teamserver-"):
            child.args = [a for a in child.args if a != "--new-match"]
        await child.start(append=True)
        self.down.discard(name)

    def _check_children(self) -> None:
        for child in self.children:
            if child.name in self.down:
                continue
            if child.process is not None and not child.running:
                raise MatchError(
                    f"{child.name} exited with code {child.returncode} "
                    f"(its output: {child.log_path}):\n{child.tail()}"
                )

    async def _follow(self) -> str:
        """Play the referee until the game is over; why it ended."""
        view = self.referee.view
        last_time, last_change = -1.0, time.monotonic()
        running_since: float | None = None  # wall time the game first ran in a timed phase
        heard = False
        while not self._stop.is_set():
            self._check_children()
            for log in self.team_logs.values():
                log.poll()
            if running_since is None and view.state == "RUNNING" and view.phase in TIMED:
                running_since = time.monotonic()
            over = view.phase == "POST_GAME"
            if (
                not heard
                and running_since is not None
                and view.game_time >= HEARING_GAME_TIME
                # a fast lockstep game can end before the wall time has passed: check then
                and (over or time.monotonic() - running_since >= HEARING_WALL_TIME)
            ):
                heard = True
                reason = deafness(self.settings, {c: t.activity for c, t in self.team_logs.items()})
                if reason is not None:
                    raise MatchError(reason)
            if self._on_progress is not None:
                self._on_progress(self.progress)
            for hook in self._hooks:
                await hook.poll(self)
            if view.phase == "POST_GAME":
                if self.settings.refbox is not None:
                    await self._settle()
                return "game over"
            self._referee_decides()
            if view.game_time != last_time or view.state != "RUNNING":
                last_time, last_change = view.game_time, time.monotonic()
            elif time.monotonic() - last_change > STALL:
                raise MatchError(f"the game clock stood still for {STALL:g} s at {last_time:.1f}")
            await asyncio.sleep(POLL)
        return "interrupted"

    async def _settle(self) -> None:
        """After game over, one more GameState and MachineInfo: the ones that carry the last
        awards and verdicts (a GameState lags an award by a tick). A liveness bound only."""
        record = self.referee.record
        seen = (record.game_states, record.machine_infos)
        deadline = time.monotonic() + SETTLE
        while time.monotonic() < deadline and not self._stop.is_set():
            if record.game_states > seen[0] and record.machine_infos > seen[1]:
                return
            await asyncio.sleep(0.05)

    def _referee_decides(self) -> None:
        """Phase changes the match's settings ask for, as a referee would make them."""
        s, view = self.settings, self.referee.view
        wanted: str | None = None
        if view.phase == "EXPLORATION":
            if s.exploration_time is not None and view.game_time >= s.exploration_time:
                wanted = "production" if "production" in s.phases else "post_game"
        elif view.phase == "PRODUCTION":
            over = s.production_time is not None and view.game_time >= s.production_time
            enough = s.end_after_deliveries is not None and (
                sum(view.delivered.values()) >= s.end_after_deliveries
            )
            if over or enough or "production" not in s.phases:
                wanted = "post_game"
        if wanted is not None and wanted != self._requested:
            self._requested = wanted
            self.referee.set_phase(wanted)

    async def _stop_all(self, outcome: dict[str, Any]) -> dict[str, Any]:
        """Agents first, then the teamservers (they flush their stores), then the simulator
        and the referee box (it writes its report)."""
        await self.referee.close()
        codes: dict[str, int | None] = {}
        for group in (self.agents, list(self.teamservers.values())):
            results = await asyncio.gather(*(c.stop() for c in group))
            codes.update({c.name: r for c, r in zip(group, results, strict=True)})
        if self.env is not None:
            await self.env.stop()
            codes["simulator"] = self.env.simulator.returncode
            if self.settings.refbox is None:
                codes["refbox"] = self.env.refbox.returncode
        outcome = {
            **outcome,
            "wall_seconds": round(time.time() - self._started, 3),
            "exit_codes": codes,
            "robots_lost_while_playing": {
                c: log.poll().lost_playing for c, log in self.team_logs.items()
            },
        }
        stores: dict[str, Path] = {
            t.color: store_path(self.run_dir, t.color) for t in self.settings.teams
        }
        summary = await self._summary(stores, outcome)
        (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
        self.summary = summary
        return summary

    async def _summary(self, stores: dict[str, Path], outcome: dict[str, Any]) -> dict[str, Any]:
        """From the emulator's game report (ours, or an external emulator's ``refbox_report``
        once written), else from what the referee saw over TCP."""
        s = self.settings
        report: dict[str, Any] | None = None
        if s.refbox is None and self.env is not None:
            report = self.env.report()
        elif s.refbox_report is not None:
            report = await fresh_report(s.refbox_report, self._started, REPORT_WAIT)
            if report is None:
                outcome = {**outcome, "report_missing": str(s.refbox_report)}
        if report is None and s.refbox is not None:
            view, record = self.referee.view, self.referee.record
            return observed_summary(s, view, record, stores, outcome)
        return {**build_summary(s, report, stores, outcome), "source": "referee box report"}


async def fresh_report(path: Path, since: float, wait: float) -> dict[str, Any] | None:
    """The game report at ``path`` once it is of this game (written after ``since``, a
    finished game), waiting up to ``wait`` wall seconds; None if none came."""
    deadline = time.monotonic() + wait
    while True:
        try:
            if path.stat().st_mtime >= since:
                report = json.loads(path.read_text())
                if isinstance(report, dict) and report.get("phase") == "POST_GAME":
                    return report
        except (OSError, ValueError):
            pass
        if time.monotonic() > deadline:
            return None
        await asyncio.sleep(0.2)
