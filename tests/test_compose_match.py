"""docker-compose.yml played for real: a short lockstep exploration (60 game seconds) by the
eleven containers, chosen with the file's environment variables, as the README's command plays
the full match. Needs a Docker engine and Compose v2: CI starts its own (``.ci/compose.sh``), so
there a missing one fails this test with the reason; elsewhere it skips."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from match_runner.processes.ports import PortInUse, check_free
from tests.support.docker_cli import ROOT, compose_command, docker, engine_version

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(900)]
PROJECT = "rcll-test-match"  # not the file's own name: a developer's match is left alone
SHORT = {"RCLL_LOCKSTEP": "1", "RCLL_PHASES": "exploration", "RCLL_EXPLORATION_TIME": "60"}
#: the file's TCP ports on the host (host networking)
PORTS = {4444: "referee box", 4450: "robot links", 4460: "cyan robots", 4461: "magenta robots"}
BUILD_TIMEOUT, MATCH_TIMEOUT = 600.0, 300.0  # wall seconds: a fresh build; the match


def run(args: list[str], env: dict[str, str], timeout: float) -> tuple[float, str]:
    """``docker ARGS`` from the project's folder: (wall seconds, its output); a failure
    raises with the output's tail."""
    started = time.monotonic()
    done = subprocess.run(
        ["docker", *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout,
        check=False,
    )  # fmt: skip
    output = done.stdout + done.stderr
    if done.returncode != 0:
        tail = "\n".join(output.splitlines()[-40:])
        pytest.fail(f"docker {' '.join(args)} exited {done.returncode}:\n{tail}", pytrace=False)
    return time.monotonic() - started, output


def exit_codes(compose: list[str], env: dict[str, str]) -> dict[str, tuple[str, int]]:
    """Every container of the project: service -> (state, exit code)."""
    lines = docker(*compose, "ps", "--all", "--format", "json", env=env).splitlines()
    rows: list[dict[str, Any]] = [json.loads(line) for line in lines if line.strip()]
    return {row["Service"]: (row["State"], int(row["ExitCode"])) for row in rows}


def events(path: Path, name: str) -> int:
    """How often a JSON-lines log says ``name``."""
    return sum(json.loads(line).get("event") == name for line in path.read_text().splitlines())


def test_a_short_lockstep_exploration_played_by_the_compose_services(tmp_path: Path) -> None:
    compose = compose_command(PROJECT)
    engine = engine_version()
    env = {**os.environ, **SHORT, "RCLL_MATCH_DIR": str(tmp_path)}
    services = docker(*compose, "config", "--services", env=env).split()
    assert len(services) == 11  # the match: no profile
    try:
        built, _ = run([*compose, "build"], env, BUILD_TIMEOUT)
        try:  # checked after the build, right before the services take the ports
            check_free(PORTS)
        except PortInUse as error:
            pytest.fail(f"the compose match cannot start: {error}", pytrace=False)
        played, output = run(
            [*compose, "up", "--abort-on-container-exit", "--exit-code-from", "referee"],
            env, MATCH_TIMEOUT,
        )  # fmt: skip
        codes = exit_codes(compose, env)
    finally:
        docker(*compose, "down", "--remove-orphans", env=env, timeout=120)
    print(f"engine {engine}: build {built:.0f} s, match {played:.0f} s wall")
    assert codes == {name: ("exited", 0) for name in services}, output[-3000:]

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["played"] and summary["stopped_because"] == "game over"
    assert summary["clock"] == "lockstep" and summary["phases"] == ["exploration"]
    assert summary["source"] == "referee box report"
    assert 60 <= summary["game"]["game_time"] < 70
    points = {color: team["points"] for color, team in summary["teams"].items()}
    assert set(points) == {"cyan", "magenta"} and min(points.values()) > 0, points
    print(f"points {points}")

    # the healthchecks open no connection: the referee box saw the simulator and the referee
    # only, the simulator one link per robot
    assert events(tmp_path / "refbox.log.jsonl", "tcp client connected") == 2
    assert events(tmp_path / "simulator.log.jsonl", "robot link connected") == 6
