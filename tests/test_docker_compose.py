"""docker-compose.yml is valid and plays what ``rcll match`` plays (no Docker engine in CI: the
file is parsed, checked against the Compose rules it uses, every command is parsed by the real
CLI parser of its program, and the match's services are checked against each other and against
the command lines ``rcll match`` gives the same processes)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import click
import pytest
import yaml

from match_runner.commands import agent_args, teamserver_args
from match_runner.match import Match
from match_runner.match_settings import MatchSettings
from rcll_cli import cli

ROOT = Path(__file__).resolve().parent.parent
COMPOSE = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
SERVICES: dict[str, Any] = COMPOSE["services"]
KNOWN_KEYS = {
    "build", "image", "network_mode", "volumes", "command", "stop_signal", "healthcheck",
    "depends_on", "profiles", "environment", "ports", "init",
}  # fmt: skip
MATCH_DIR = "/match"
AGENTS = [f"agent-{c}-{n}" for c in ("cyan", "magenta") for n in (1, 2, 3)]
TEAMSERVERS = ["teamserver-cyan", "teamserver-magenta"]
MATCH = ["refbox", "simulator", *TEAMSERVERS, *AGENTS, "referee"]
#: the module ``rcll match`` runs -> the ``rcll`` subcommand of the same program
SUBCOMMAND = {
    "refbox_emulator": "refbox",
    "physics_sim": "simulator",
    "teamserver": "teamserver",
    "robot_agent": "agent",
}


def parse(args: list[str]) -> tuple[str, dict[str, Any]]:
    """An ``rcll`` command line through the real parser: (subcommand, its parameters)."""
    group_ctx = cli.make_context("rcll", list(args), resilient_parsing=False)
    sub_name, sub_cmd, sub_args = cli.resolve_command(group_ctx, list(args))
    assert sub_cmd is not None and sub_name is not None, f"unknown subcommand in {args}"
    ctx = sub_cmd.make_context(sub_name, list(sub_args), parent=group_ctx)
    return sub_name, dict(ctx.params)


def params(service: str) -> dict[str, Any]:
    return parse(SERVICES[service]["command"])[1]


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
    test = " ".join(SERVICES[service]["healthcheck"]["test"])
    found = re.search(r"create_connection\(\('127\.0\.0\.1', (\d+)\)", test)
    assert found, f"{service}: healthcheck is not a TCP connect: {test}"
    return int(found.group(1))


# -- the file and its image ----------------------------------------------------------------------
def test_every_service_runs_the_one_image_on_the_host_network() -> None:
    images = {s["image"] for s in SERVICES.values()}
    assert len(images) == 1
    for name, service in SERVICES.items():
        assert set(service) <= KNOWN_KEYS, f"{name}: unknown keys {set(service) - KNOWN_KEYS}"
        assert service["build"]["context"] == "."
        assert (ROOT / service["build"]["dockerfile"]).is_file()
        # host networking: the refbox's loopback broadcasts reach every container's programs
        assert service["network_mode"] == "host"
        assert service["stop_signal"] == "SIGINT" and service["init"] is True
        assert all(isinstance(a, str) for a in service["command"])


def test_the_match_is_the_default_and_the_environment_alone_a_profile() -> None:
    assert [n for n, s in SERVICES.items() if "profiles" not in s] == MATCH
    assert {n for n, s in SERVICES.items() if s.get("profiles") == ["env"]} == {
        "env-refbox", "env-simulator"
    }  # fmt: skip
    assert SERVICES["env-simulator"]["depends_on"]["env-refbox"]["condition"] == "service_healthy"


@pytest.mark.parametrize("name", sorted(SERVICES))
def test_every_command_is_a_valid_rcll_invocation(name: str) -> None:
    try:
        parse(SERVICES[name]["command"])
    except click.UsageError as error:  # pragma: no cover - the assertion message is the point
        pytest.fail(f"{name}: {error}")


# -- the same match as rcll match ----------------------------------------------------------------
def test_the_processes_run_with_the_command_lines_rcll_match_gives_them() -> None:
    settings = MatchSettings(run_dir=Path(MATCH_DIR))  # rcll match's defaults, folder /match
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
        assert parse(SERVICES[name]["command"])[0] == theirs[0]
        assert comparable(params(name)) == comparable(theirs[1]), name


def test_the_referee_plays_the_referee_box_of_the_file_for_its_teams() -> None:
    sub, ref = parse(SERVICES["referee"]["command"])
    assert sub == "match" and ref["referee_only"] and ref["refbox"] == ("127.0.0.1", 4444)
    assert ref["run_dir"] == Path(MATCH_DIR)
    assert ref["refbox_report"] == params("refbox")["report_path"]
    assert ref["phases"] == "exploration,production" and ref["team_count"] == 2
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
