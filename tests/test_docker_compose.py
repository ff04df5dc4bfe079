"""docker-compose.yml is valid and plays what ``rcll match`` plays: the file is parsed, checked
against the Compose rules it uses (and the engine versions it promises), its environment
variables are put in as Compose does (checked against ``docker compose config``), every command
is parsed by the real CLI parser of its program, and the match's services are checked against
each other and against the command lines ``rcll match`` gives the same processes with the same
clock and phases. tests/test_compose_match.py plays it under Docker."""

from __future__ import annotations

import json
import os
import re
import shlex
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import click
import pytest
import yaml

from match_runner.match.commands import agent_args, teamserver_args
from match_runner.match.match import Match
from match_runner.match.settings import MatchSettings
from rcll_cli import cli
from tests.support.docker_cli import compose_command, docker

ROOT = Path(__file__).resolve().parent.parent
COMPOSE = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
SERVICES: dict[str, Any] = COMPOSE["services"]
HEALTHCHECK_KEYS = {"test", "interval", "timeout", "start_period", "retries"}  # Engine 20.10
KNOWN_KEYS = {
    "build", "image", "network_mode", "volumes", "command", "stop_signal", "healthcheck",
    "depends_on", "profiles", "environment", "ports", "init",
}  # fmt: skip
MATCH_DIR = "/match"
AGENTS = [f"agent-{c}-{n}" for c in ("cyan", "magenta") for n in (1, 2, 3)]
TEAMSERVERS = ["teamserver-cyan", "teamserver-magenta"]
MATCH = ["refbox", "simulator", *TEAMSERVERS, *AGENTS, "referee"]
#: the services each `docker compose up` (or `run`) of the README starts, the first builds
GROUPS = {"match": MATCH, "env": ["env-refbox", "env-simulator"], "tools": ["refbox-shell"]}
#: environments of the file -> the ``MatchSettings`` of ``rcll match`` that play the same match
CLOCKS: dict[str, tuple[dict[str, str], dict[str, Any]]] = {
    "defaults": ({}, {}),
    "short lockstep exploration": (
        {"RCLL_LOCKSTEP": "1", "RCLL_PHASES": "exploration", "RCLL_EXPLORATION_TIME": "60"},
        {"lockstep": True, "phases": ("exploration",), "exploration_time": 60.0},
    ),
    "4x, both phases shortened": (
        {"RCLL_SPEED": "4", "RCLL_EXPLORATION_TIME": "90", "RCLL_PRODUCTION_TIME": "300"},
        {"speed": 4.0, "exploration_time": 90.0, "production_time": 300.0},
    ),
    "production alone": ({"RCLL_PHASES": "production"}, {"phases": ("production",)}),
}
#: Compose's ${NAME:-default} and ${NAME:+alternative}, the only forms the file may use
VARIABLE = re.compile(r"\$\{(?P<name>[A-Z][A-Z0-9_]*)(?::(?P<op>[-+])(?P<word>[^${}]*))?\}")
#: the module ``rcll match`` runs -> the ``rcll`` subcommand of the same program
SUBCOMMAND = {
    "refbox_emulator": "refbox",
    "physics_sim": "simulator",
    "teamserver": "teamserver",
    "robot_agent": "agent",
}


def interpolate(text: str, env: Mapping[str, str]) -> str:
    """``text`` with the variables put in as Compose does (a colon form treats an empty value
    as unset)."""

    def value(found: re.Match[str]) -> str:
        given = env.get(found["name"], "")
        if found["op"] == "-":
            return given or found["word"]
        if found["op"] == "+":
            return found["word"] if given else ""
        raise AssertionError(f"{found[0]}: the file gives every variable a default")

    out = VARIABLE.sub(value, text)
    assert "$" not in out, f"a form this check does not know: {text}"
    return out


def command(service: str, env: Mapping[str, str] | None = None) -> list[str]:
    """The service's command line as Compose runs it (a string is split as a shell would)."""
    raw = SERVICES[service]["command"]
    if isinstance(raw, str):
        return shlex.split(interpolate(raw, env or {}))
    return [interpolate(arg, env or {}) for arg in raw]


def parse(args: list[str]) -> tuple[str, dict[str, Any]]:
    """An ``rcll`` command line through the real parser: (subcommand, its parameters)."""
    group_ctx = cli.make_context("rcll", list(args), resilient_parsing=False)
    sub_name, sub_cmd, sub_args = cli.resolve_command(group_ctx, list(args))
    assert sub_cmd is not None and sub_name is not None, f"unknown subcommand in {args}"
    ctx = sub_cmd.make_context(sub_name, list(sub_args), parent=group_ctx)
    return sub_name, dict(ctx.params)


def params(service: str, env: Mapping[str, str] | None = None) -> dict[str, Any]:
    return parse(command(service, env))[1]


def comparable(values: dict[str, Any]) -> dict[str, Any]:
    """Parameters with repeated options as sorted tuples (their order does not matter)."""
    return {k: tuple(sorted(v)) if isinstance(v, tuple) and k != "refbox" else v
            for k, v in values.items()}  # fmt: skip


def port(endpoint: str | tuple[str, int]) -> int:
    """The port of ``HOST:PORT`` (or of an endpoint the parser made a tuple)."""
    if isinstance(endpoint, tuple):
        return endpoint[1]
    return int(endpoint.rpartition(":")[2])


def mirrored(pair: str) -> str:
    """A team program's SEND/RECV for the referee box's SEND/RECV."""
    send, _, recv = pair.partition("/")
    return f"{recv}/{send}"


def healthcheck_port(service: str) -> int:
    """The port whose listening socket the healthcheck looks for in /proc/net/tcp{,6} (a probe
    that opens no connection, so that the service has nothing to log)."""
    test = SERVICES[service]["healthcheck"]["test"]
    assert test[:3] == ["CMD", "grep", "-qsE"] and test[4:] == ["/proc/net/tcp", "/proc/net/tcp6"]
    found = re.fullmatch(r":([0-9A-F]{4}) \[0-9A-F\]\+:0000 0A", test[3])  # local port, LISTEN
    assert found, f"{service}: not a listening-socket probe: {test}"
    return int(found.group(1), 16)


# -- the file and its image ----------------------------------------------------------------------
def test_every_service_runs_the_one_image_on_the_host_network() -> None:
    images = {s["image"] for s in SERVICES.values()}
    assert len(images) == 1
    for name, service in SERVICES.items():
        assert set(service) <= KNOWN_KEYS, f"{name}: unknown keys {set(service) - KNOWN_KEYS}"
        # host networking: the refbox's loopback broadcasts reach every container's programs
        assert service["network_mode"] == "host"
        assert service["stop_signal"] == "SIGINT" and service["init"] is True
        raw = service["command"]
        assert isinstance(raw, str) or all(isinstance(a, str) for a in raw)


def test_the_first_service_of_each_group_builds_the_image_and_no_other() -> None:
    assert sorted(n for group in GROUPS.values() for n in group) == sorted(SERVICES)
    for group, names in GROUPS.items():
        builders = [n for n in names if "build" in SERVICES[n]]
        assert builders == names[:1], f"{group}: built by {builders}"
        build = SERVICES[builders[0]]["build"]
        assert build["context"] == "." and (ROOT / build["dockerfile"]).is_file()
        assert build["network"] == "host"  # pip reaches the package index as the host does
        assert "depends_on" not in SERVICES[builders[0]]  # it starts first


def test_nothing_needs_an_engine_newer_than_20_10() -> None:
    """Compose v2 refuses ``healthcheck.start_interval`` on an engine before 25."""
    assert set(COMPOSE) <= {"name", "services"} | {k for k in COMPOSE if k.startswith("x-")}
    for name, service in SERVICES.items():
        if "healthcheck" in service:
            keys = set(service["healthcheck"])
            assert keys <= HEALTHCHECK_KEYS, f"{name}: {keys - HEALTHCHECK_KEYS}"


def test_the_match_is_the_default_and_the_environment_alone_a_profile() -> None:
    assert [n for n, s in SERVICES.items() if "profiles" not in s] == MATCH
    assert {n for n, s in SERVICES.items() if s.get("profiles") == ["env"]} == {
        "env-refbox", "env-simulator"
    }  # fmt: skip
    assert SERVICES["env-simulator"]["depends_on"]["env-refbox"]["condition"] == "service_healthy"


@pytest.mark.parametrize("clock", sorted(CLOCKS))
@pytest.mark.parametrize("name", sorted(SERVICES))
def test_every_command_is_a_valid_rcll_invocation(name: str, clock: str) -> None:
    try:
        parse(command(name, CLOCKS[clock][0]))
    except click.UsageError as error:  # pragma: no cover - the assertion message is the point
        pytest.fail(f"{name}: {error}")


@pytest.mark.parametrize("clock", sorted(CLOCKS))
def test_the_variables_go_in_as_docker_compose_config_puts_them(clock: str) -> None:
    """This file's reading of the variables, checked against Compose's own (``docker compose
    config`` needs no engine)."""
    compose = compose_command()
    env = {"PATH": os.environ.get("PATH", ""), "HOME": os.environ.get("HOME", "/root")}
    config = json.loads(
        docker(*compose, "--profile", "env", "--profile", "tools", "config", "--format", "json",
               env={**env, **CLOCKS[clock][0]})
    )  # fmt: skip
    assert sorted(config["services"]) == sorted(SERVICES)
    for name, service in config["services"].items():
        assert service["command"] == command(name, CLOCKS[clock][0]), name


# -- the same match as rcll match ----------------------------------------------------------------
@pytest.mark.parametrize("clock", sorted(CLOCKS))
def test_the_processes_run_with_the_command_lines_rcll_match_gives_them(clock: str) -> None:
    env, same = CLOCKS[clock]
    settings = MatchSettings(run_dir=Path(MATCH_DIR), **same)  # folder /match
    game = Match(settings)
    runner: dict[str, list[str]] = {
        "refbox": game.env.refbox.args if game.env else [],
        "simulator": game.env.simulator.args if game.env else [],
    }
    for team in settings.teams:
        runner[f"teamserver-{team.color}"] = teamserver_args(settings, team)
        for n in range(1, team.robots + 1):
            runner[f"agent-{team.color}-{n}"] = agent_args(settings, team, n)
    assert set(runner) == set(MATCH) - {"referee"}
    for name, args in runner.items():
        assert args[1] == "-m"
        theirs = parse([SUBCOMMAND[args[2]], *args[3:]])
        ours = parse(command(name, env))
        assert ours[0] == theirs[0]
        if name in TEAMSERVERS:
            # the one difference: production on whatever the phases, as it is off for rcll
            # match without production; it plays only in PRODUCTION, a phase such a game skips
            assert ours[1]["production"] is True
            ours[1]["production"] = theirs[1]["production"]
        assert comparable(ours[1]) == comparable(theirs[1]), name


@pytest.mark.parametrize("clock", sorted(CLOCKS))
def test_the_referee_plays_the_referee_box_of_the_file_for_its_teams(clock: str) -> None:
    env, same = CLOCKS[clock]
    settings = MatchSettings(run_dir=Path(MATCH_DIR), **same)
    sub, ref = parse(command("referee", env))
    assert sub == "match" and ref["referee_only"] and ref["refbox"] == ("127.0.0.1", 4444)
    assert ref["run_dir"] == Path(MATCH_DIR)
    assert ref["refbox_report"] == params("refbox")["report_path"]
    assert ref["team_count"] == 2
    assert tuple(ref["phases"].split(",")) == settings.phases
    assert (ref["lockstep"], ref["speed"]) == (settings.lockstep, settings.speed)
    assert ref["exploration_time"] == settings.exploration_time
    assert ref["production_time"] == settings.production_time
    names = dict(n.split("=", 1) for n in ref["names"])
    keys = dict(k.split("=", 1) for k in ref["keys"])
    for color in ("cyan", "magenta"):
        server = params(f"teamserver-{color}")
        assert (names[color], keys[color]) == (server["team_name"], server["key"])
    assert ref["robots"] == ("3",)
    assert ref["seed"] == params("simulator")["seed"] == params("refbox")["seed"]


# -- the services agree with each other ----------------------------------------------------------
def test_ports_keys_and_names_agree_across_the_services() -> None:
    refbox, sim = params("refbox"), params("simulator")
    assert port(sim["refbox"]) == refbox["tcp_port"] == 4444
    assert sim["expected_robots"] == len(AGENTS)
    keys = dict(refbox["team_keys"])
    assert set(refbox["teams"]) == set(keys)
    channels = {"cyan": refbox["cyan_ports"], "magenta": refbox["magenta_ports"]}
    servers = {c: params(f"teamserver-{c}") for c in ("cyan", "magenta")}
    assert len({s["robot_port"] for s in servers.values()}) == 2
    for color, server in servers.items():
        assert server["color"] == color and keys[server["team_name"]] == server["key"]
        assert server["refbox_host"] == refbox["host"] == "127.255.255.255"
        assert server["public_ports"] == mirrored(refbox["public_ports"])
        assert server["team_ports"] == mirrored(channels[color])
    numbers: dict[str, set[int]] = {"cyan": set(), "magenta": set()}
    for name in AGENTS:
        agent = params(name)
        server = servers[agent["color"]]
        numbers[agent["color"]].add(agent["number"])
        assert name == f"agent-{agent['color']}-{agent['number']}"
        assert port(agent["teamserver_address"]) == server["robot_port"]  # its team's server
        assert port(agent["sim_address"]) == sim["robot_port"]
        assert (agent["team_name"], agent["key"]) == (server["team_name"], server["key"])
        assert (agent["refbox_host"], agent["public_ports"], agent["team_ports"]) == (
            server["refbox_host"], server["public_ports"], server["team_ports"]
        )  # fmt: skip
    assert numbers == {"cyan": {1, 2, 3}, "magenta": {1, 2, 3}}


def test_every_process_writes_its_own_files_into_the_match_folder_on_the_volume() -> None:
    written: list[Path] = []
    for name in MATCH:
        volumes = SERVICES[name]["volumes"]
        assert len(volumes) == 1 and volumes[0].rsplit(":", 1)[1] == MATCH_DIR, name
        assert volumes[0] == "${RCLL_MATCH_DIR:-./runs/compose-match}:/match"
        values = params(name)
        for key in ("log_file", "report_path", "picture"):
            if values.get(key) is not None:
                written.append(Path(values[key]))
        if "store_url" in values:
            written.append(Path(values["store_url"].removeprefix("sqlite+aiosqlite:///")))
    assert all(p.parent == Path(MATCH_DIR) for p in written), written
    assert len(set(written)) == len(written) == 2 + 2 + 2 * 2 + len(AGENTS)
    # the referee reads what the teamservers log and store, where they write it
    assert Path(MATCH_DIR) / "teamserver-cyan.log.jsonl" in written
    assert Path(MATCH_DIR) / "teamserver-magenta.sqlite" in written


def test_services_start_in_order_each_once_what_it_needs_answers() -> None:
    listens = {
        "refbox": params("refbox")["tcp_port"],
        "simulator": params("simulator")["robot_port"],
        **{name: params(name)["robot_port"] for name in TEAMSERVERS},
    }
    for name, listening in listens.items():
        assert healthcheck_port(name) == listening, name

    def needs(name: str) -> dict[str, str]:
        return {k: v["condition"] for k, v in SERVICES[name].get("depends_on", {}).items()}

    assert needs("refbox") == {}
    assert needs("simulator") == {"refbox": "service_healthy"}
    for name in TEAMSERVERS:
        assert needs(name) == {"refbox": "service_healthy"}
    for name in AGENTS:
        color = name.split("-")[1]
        assert needs(name) == {
            "simulator": "service_healthy", f"teamserver-{color}": "service_healthy"
        }  # fmt: skip
    assert needs("referee") == {
        **{name: "service_healthy" for name in listens},
        **{name: "service_started" for name in AGENTS},
    }


def test_dockerfile_copies_existing_paths_and_installs_the_project() -> None:
    lines = (ROOT / "Dockerfile").read_text().splitlines()
    copies = [line.split()[1:-1] for line in lines if line.startswith("COPY")]
    for sources in copies:
        for source in sources:
            assert (ROOT / source).exists(), source
    packages = {Path(s[0]).name for s in copies if len(s) == 1 and (ROOT / s[0]).is_dir()}
    assert {
        "wireformat", "field_model", "refbox_emulator", "physics_sim", "rcll_cli",
        "teamserver", "robot_agent", "match_runner",
    } <= packages  # fmt: skip
    assert any(line.startswith("RUN pip install") for line in lines)
    assert any(line.startswith("ENTRYPOINT") and "rcll" in line for line in lines)
