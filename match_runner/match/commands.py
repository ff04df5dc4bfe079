"""The command lines of a match's team programs: one teamserver per team and one robot agent per
robot, all on loopback, every UDP channel sent to a broadcast address (``udp_host``, by default
the loopback one) so that every program of a team hears the referee box. Ports mirror the
referee box's pairs (it sends the public channel to 4444 and listens on 4445, so a team program
listens on 4444 and sends to 4445).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.processes.child import python_module
from match_runner.processes.ports import Ports

HOST = "127.0.0.1"


def team_channel(ports: Ports, color: str) -> tuple[int, int]:
    """The referee box's (send, receive) ports of a team's channel."""
    return ports.cyan if color == "cyan" else ports.magenta


def robot_server_port(ports: Ports, color: str) -> int:
    """The TCP port the team's teamserver accepts its robots on."""
    return ports.teamservers[0 if color == "cyan" else 1]


def _mirrored(pair: tuple[int, int]) -> str:
    """A team program's SEND/RECV for the referee box's (send, receive) pair."""
    return f"{pair[1]}/{pair[0]}"


def store_path(run_dir: Path, color: str) -> Path:
    return run_dir / f"teamserver-{color}.sqlite"


def _first_speed(settings: MatchSettings) -> float:
    """The teamserver's first guess of the game's speed (it learns it from GameState)."""
    return settings.speed if settings.speed > 0 and not settings.lockstep else 1.0


def teamserver_args(settings: MatchSettings, team: TeamEntry) -> list[str]:
    p, run = settings.ports, settings.run_dir.resolve()
    args = [
        "--team-name", team.name, "--color", team.color, "--key", team.key,
        "--store-url", f"sqlite+aiosqlite:///{store_path(run, team.color)}", "--new-match",
        "--scheduler", team.scheduler, "--k", str(team.k), "--o-min", str(team.o_min),
        "--production" if "production" in settings.phases else "--no-production",
        "--seed", str(settings.seed),
        "--refbox-host", settings.udp_host,
        "--public", _mirrored(p.public), "--team", _mirrored(team_channel(p, team.color)),
        "--robot-port", str(robot_server_port(p, team.color)),
        "--game-speed", str(_first_speed(settings)),
        "--log-level", settings.log_level,
        "--log-file", str(run / f"teamserver-{team.color}.log.jsonl"),
    ]  # fmt: skip
    return python_module("teamserver", *args)


def agent_args(settings: MatchSettings, team: TeamEntry, number: int) -> list[str]:
    """The robot agent's command-line contract (docs/robot-agent.md)."""
    p, run = settings.ports, settings.run_dir.resolve()
    args = [
        "--team-name", team.name, "--color", team.color, "--number", str(number),
        "--key", team.key,
        "--sim", f"{HOST}:{p.robots}",
        "--teamserver", f"{HOST}:{robot_server_port(p, team.color)}",
        "--refbox-host", settings.udp_host,
        "--public", _mirrored(p.public), "--team", _mirrored(team_channel(p, team.color)),
        "--log-level", settings.log_level,
        "--log-file", str(run / f"agent-{team.color}-{number}.log.jsonl"),
    ]  # fmt: skip
    return python_module(settings.agent_module, *args)


def agent_program_missing(module: str) -> str | None:
    """Why ``python -m module`` cannot run, or None. Looks for the module's files without
    importing it (the runner imports no process package)."""
    top = module.split(".", 1)[0]
    spec = importlib.util.find_spec(top)
    if spec is None:
        return f"the robot agent program {module!r} is not installed"
    if "." in module:
        return None  # a submodule's file is found by python -m itself
    locations = list(spec.submodule_search_locations or [])
    if locations and not any((Path(loc) / "__main__.py").exists() for loc in locations):
        return (
            f"the robot agent program is missing: package {module!r} has no __main__.py, so "
            f"'python -m {module}' cannot run"
        )
    return None
