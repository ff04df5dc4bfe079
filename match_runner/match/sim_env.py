"""The RCLL simulation environment: the referee-box emulator and the simulator as one product.

``SimEnvironment`` starts both as child processes with matching settings, waits until both
answer, tells where robots and team software connect, follows the game over the referee box's
TCP port, and stops both when asked or when either dies. It talks only to the referee box
it started: before starting anything it checks that the TCP ports are free (a foreign referee
box on the port stops the run with a one-line error naming the port and ``--port-base``), and a
child counts as up only once its own log says it listens, so a child that dies at start stops
the run at once and nothing reaches another program's port. The run folder:

    run/refbox.out, run/refbox.log.jsonl        the emulator's console and structured log
    run/simulator.out, run/simulator.log.jsonl  the simulator's
    run/refbox-report.json                       the emulator's game report
    run/field.png                                top-down picture of the field at the end
    run/summary.json                             points per team, phase, exit codes
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from match_runner.processes.child import Child, EnvironmentError_, python_module, start_child
from match_runner.processes.ports import LOOPBACK_BROADCAST, PortInUse, Ports, check_free
from wireformat import timestamps
from wireformat.msgs.llsf_msgs import GameInfo_pb2, GameState_pb2, Team_pb2
from wireformat.transport import Received, StreamClient

#: the referee box's default key (Carologistics), also the teamserver's and the agent's default
DEFAULT_KEYS = {"Carologistics": "randomkey"}


@dataclass(frozen=True)
class SimEnvSettings:
    run_dir: Path
    seed: int = 0
    fixture: Path | None = None
    speed: float = 1.0  # 0: as fast as possible
    lockstep: bool = False
    # paced: the simulator runs at most this many steps ahead of the slowest robot (robots
    # answer a SimTick per step); 0: robots keep up on their own or fall behind
    robot_lead_steps: int = 0
    expected_robots: int = 0
    ports: Ports = field(default_factory=Ports)
    cyan: str | None = None
    magenta: str | None = None
    team_keys: tuple[tuple[str, str], ...] = ()  # (team name, key); default Carologistics
    processing_time_scale: float = 1.0
    sim_link_extensions: bool = True  # False: the emulator's simulator link as a real refbox's
    refbox_behaviour: str = "emulator"  # the emulator's --behave: emulator or real-2016-1
    external_refbox: bool = False
    """A referee box runs already at ``host``:``ports.refbox_tcp`` (a real 2016-1 refbox): only
    the simulator is started, following it as README's "Attaching a real referee box" says."""
    host: str = "127.0.0.1"
    udp_host: str = LOOPBACK_BROADCAST
    """Where the referee box sends its UDP channels: a broadcast address, so that several
    programs of a team on one host (a teamserver and its agents) all hear them."""
    startup_timeout: float = 20.0


@dataclass
class GameView:
    """What the environment last heard about the game."""

    phase: str = "PRE_GAME"
    state: str = "INIT"
    game_time: float = 0.0
    team_cyan: str = ""
    team_magenta: str = ""
    points_cyan: int = 0
    points_magenta: int = 0

    def line(self) -> str:
        return (
            f"{self.phase:<11} {self.state:<10} t={self.game_time:7.1f}s  "
            f"cyan {self.team_cyan or '-'} {self.points_cyan}  "
            f"magenta {self.team_magenta or '-'} {self.points_magenta}"
        )


class SimEnvironment:
    """Emulator + simulator as child processes; ``async with`` starts and stops them."""

    def __init__(
        self, settings: SimEnvSettings, on_progress: Callable[[GameView], None] | None = None
    ) -> None:
        self.settings = settings
        self.run_dir = settings.run_dir
        self.view = GameView()
        self._on_progress = on_progress
        self.refbox = Child("refbox", self._refbox_args(), self.run_dir / "refbox.out")
        self.simulator = Child("simulator", self._simulator_args(), self.run_dir / "simulator.out")
        self._watch: StreamClient | None = None
        self.died = asyncio.Event()
        self._monitor: asyncio.Task[None] | None = None
        self._started_at = 0.0
        self.game_over = asyncio.Event()

    # -- command lines ---------------------------------------------------------------------
    def _refbox_args(self) -> list[str]:
        s, p = self.settings, self.settings.ports
        args = [
            "--tcp-port", str(p.refbox_tcp),
            "--public", f"{p.public[0]}/{p.public[1]}",
            "--cyan", f"{p.cyan[0]}/{p.cyan[1]}",
            "--magenta", f"{p.magenta[0]}/{p.magenta[1]}",
            "--host", s.udp_host,
            "--report", str(self.run_dir / "refbox-report.json"),
            "--log-file", str(self.run_dir / "refbox.log.jsonl"),
            "--wait-for-simulator",
            "--machines", "simulator",
        ]  # fmt: skip
        args += ["--fixture", str(s.fixture)] if s.fixture else ["--seed", str(s.seed)]
        if not s.sim_link_extensions:
            args.append("--no-sim-link-extensions")
        args += ["--behave", s.refbox_behaviour]
        for name, key in s.team_keys:
            args += ["--team-key", f"{name}={key}"]
        for name in {n for n in (s.cyan, s.magenta) if n}:
            args += ["--team", name]
        return python_module("refbox_emulator", *args)

    def _simulator_args(self) -> list[str]:
        s, p = self.settings, self.settings.ports
        args = [
            "--refbox", f"{s.host}:{p.refbox_tcp}",
            "--robot-port", str(p.robots),
            "--seed", str(s.seed),
            "--speed", str(s.speed),
            "--picture", str(self.run_dir / "field.png"),
            "--log-file", str(self.run_dir / "simulator.log.jsonl"),
            "--processing-time-scale", str(s.processing_time_scale),
        ]  # fmt: skip
        if s.external_refbox:
            # a real refbox: the simulator's defaults (25 syncs per simulated and per wall
            # second, spaced by the re-fire guard), its GameState read before the first
            # sync, and no echo to wait for
            args.append("--refbox-does-not-echo")
        elif s.refbox_behaviour == "real-2016-1":
            # the emulator as a real refbox: the same link as to one, but fresh (no GameState
            # to read first: this emulator was started for this simulator)
            args += ["--refbox-does-not-echo", "--fresh-refbox"]
        else:
            args += self._emulator_link_args()
        # the clock starts when the expected robots are there, in every mode
        args += ["--expected-robots", str(s.expected_robots)]
        if s.lockstep:
            # one physics step per tick: robots react one step after what they saw, as when
            # paced, so a lockstep run plays the same game as a paced one
            args += ["--lockstep", "--steps-per-tick", "1"]
        elif s.robot_lead_steps:
            args += ["--robot-lead-steps", str(s.robot_lead_steps)]
        return python_module("physics_sim", *args)

    def _emulator_link_args(self) -> list[str]:
        s = self.settings
        return [
            # a sync every physics step: the referee box then acts within one step of the
            # simulator's events, whatever the speed (lockstep, 1x and 10x play the same game);
            # no wall limit: that protects a real refbox, our emulator keeps up (it acknowledges
            # and paces the simulator; with --no-sim-link-extensions it still keeps up)
            "--time-sync-hz", "60",
            "--time-sync-wall-hz", "0",
            # the emulator was started for this simulator a moment ago, and waits for its clock;
            # whether it echoes is known, not guessed from a wall-clock timeout
            "--fresh-refbox",
            "--refbox-echoes" if s.sim_link_extensions else "--refbox-does-not-echo",
            # the emulator in its own behaviour handles every message as it comes (no rule
            # cycles to share with a sync): the re-fire guard would only coarsen its clock
            "--refire-gap", "0",
        ]  # fmt: skip

    # -- lifecycle -------------------------------------------------------------------------
    async def start(self) -> None:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self._started_at = time.time()
        p = self.settings.ports
        ours = {p.robots: "simulator robot links"}
        if not self.settings.external_refbox:
            ours[p.refbox_tcp] = "referee box TCP"
        try:
            check_free(ours)
        except PortInUse as error:
            raise EnvironmentError_(str(error)) from None
        if not self.settings.external_refbox:
            await self._start_child(
                self.refbox, self.run_dir / "refbox.log.jsonl", "refbox started"
            )
        await self._start_child(
            self.simulator, self.run_dir / "simulator.log.jsonl", "simulator started"
        )
        self._watch = StreamClient(
            self.settings.host, self.settings.ports.refbox_tcp, on_message=self._on_refbox
        )
        await self._watch.start()
        await self._watch.wait_connected(self.settings.startup_timeout)
        for name, color in (
            (self.settings.cyan, Team_pb2.CYAN),
            (self.settings.magenta, Team_pb2.MAGENTA),
        ):
            if name:
                self._watch.send(GameInfo_pb2.SetTeamName(team_name=name, team_color=color))
        self._monitor = asyncio.get_running_loop().create_task(self._watch_children())

    async def _start_child(self, child: Child, log_path: Path, event: str) -> None:
        await start_child(
            child, log_path, event, self.settings.startup_timeout, self.settings.ports
        )

    async def _watch_children(self) -> None:
        while self.refbox.running and self.simulator.running:
            await asyncio.sleep(0.2)
        self.died.set()

    async def stop(self) -> dict[str, Any]:
        if self._monitor is not None:
            self._monitor.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._monitor
        if self._watch is not None:
            await self._watch.close()
        sim_code = await self.simulator.stop()
        refbox_code = await self.refbox.stop()
        summary = self.summary(refbox_code, sim_code)
        (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
        return summary

    async def __aenter__(self) -> SimEnvironment:
        try:
            await self.start()
        except BaseException:
            await self.stop()
            raise
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self.stop()

    # -- the game --------------------------------------------------------------------------
    def _on_refbox(self, received: Received) -> None:
        msg = received.message
        if not isinstance(msg, GameState_pb2.GameState):
            return
        v = self.view
        v.phase = GameState_pb2.GameState.Phase.Name(msg.phase)
        v.state = GameState_pb2.GameState.State.Name(msg.state)
        v.game_time = timestamps.seconds(msg.game_time)
        v.team_cyan, v.team_magenta = msg.team_cyan, msg.team_magenta
        v.points_cyan, v.points_magenta = msg.points_cyan, msg.points_magenta
        if v.phase == "POST_GAME":
            self.game_over.set()
        if self._on_progress is not None:
            self._on_progress(v)

    def report(self) -> dict[str, Any] | None:
        """The emulator's game report, once it has written one."""
        path = self.run_dir / "refbox-report.json"
        try:
            return json.loads(path.read_text())  # type: ignore[no-any-return]
        except (OSError, ValueError):
            return None

    def summary(self, refbox_code: int | None, sim_code: int | None) -> dict[str, Any]:
        report = self.report() or {}
        return {
            "run_dir": str(self.run_dir),
            "started": self._started_at,
            "wall_seconds": round(time.time() - self._started_at, 3),
            "settings": {
                k: (str(v) if isinstance(v, Path) else v)
                for k, v in asdict(self.settings).items()
                if k != "ports"
            },
            "last_game_state": asdict(self.view),
            "score": report.get("score"),
            "phase_totals": report.get("phase_totals"),
            "exit_codes": {"refbox": refbox_code, "simulator": sim_code},
        }

    def connection_help(self) -> str:
        s, p = self.settings, self.settings.ports
        return "\n".join(
            [
                f"run folder:       {self.run_dir}",
                f"referee box TCP:  {s.host}:{p.refbox_tcp} (rcll referee --port {p.refbox_tcp})",
                f"public channel:   send to {p.public[1]}, listen on {p.public[0]} "
                f"(UDP; the referee box sends to {s.udp_host})",
                f"cyan channel:     send to {p.cyan[1]}, listen on {p.cyan[0]} (AES once named)",
                f"magenta channel:  send to {p.magenta[1]}, listen on {p.magenta[0]}",
                f"robot links:      {s.host}:{p.robots} (TCP, rcll_sim; docs/robot-link.md)",
                f"teamservers:      cyan {s.host}:{p.teamservers[0]}, magenta "
                f"{s.host}:{p.teamservers[1]} (TCP, rcll_team; docs/team-link.md)",
                "clock:            "
                + (
                    "lockstep"
                    if s.lockstep
                    else ("as fast as possible" if s.speed == 0 else f"{s.speed:g}x real time")
                ),
                "your team, each in its own terminal (one agent per robot):",
                *(f"  {line}" for line in team_commands(s)),
            ]
        )


def team_commands(s: SimEnvSettings) -> list[str]:
    """The ``rcll teamserver`` and ``rcll agent`` command lines that play in this environment
    by hand: the environment's ports (options only where they are not the defaults) and each
    named team's name, colour and key (the first team Carologistics, cyan, when none is)."""
    p, moved = s.ports, s.ports != Ports()
    teams = [(c, n) for c, n in (("cyan", s.cyan), ("magenta", s.magenta)) if n]
    lines: list[str] = []
    for color, name in teams or [("cyan", "Carologistics")]:
        key = dict(s.team_keys).get(name, DEFAULT_KEYS.get(name, ""))
        who = []
        if name != "Carologistics":
            who += ["--team-name", name]
        if color != "cyan":
            who += ["--color", color]
        if key != "randomkey":
            who += ["--key", key or "''"]
        channel = p.cyan if color == "cyan" else p.magenta
        robots = p.teamservers[0 if color == "cyan" else 1]
        udp = [f"--public {p.public[1]}/{p.public[0]}", f"--team {channel[1]}/{channel[0]}"]
        server = [f"--robot-port {robots}", *udp] if moved else []
        agent = [f"--sim {s.host}:{p.robots}", f"--teamserver {s.host}:{robots}", *udp]
        lines.append(" ".join(["rcll teamserver", *who, *server]))
        for number in (1, 2, 3):
            options = [*who, "--number", str(number), *(agent if moved else [])]
            lines.append(" ".join(["rcll agent", *options]))
    return lines
