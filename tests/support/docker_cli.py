"""The Docker tools the compose tests use. CI installs and starts them (``.ci/compose.sh``), so
there their absence fails the test with the reason; without CI set, the test skips with it (a
developer without Docker)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import NoReturn

import pytest

ROOT = Path(__file__).resolve().parents[2]
COMPOSE_FILE = ROOT / "docker-compose.yml"


def unavailable(what: str, reason: str) -> NoReturn:
    """Fail in CI, skip elsewhere; CI's own setup error (``RCLL_CI_DOCKER_ERROR``) is added."""
    setup = os.environ.get("RCLL_CI_DOCKER_ERROR")
    message = f"{what}: {reason}" + (f" ({setup})" if setup else "")
    if os.environ.get("CI"):
        pytest.fail(f"CI provides {message}", pytrace=False)
    pytest.skip(message)


def docker(*args: str, env: dict[str, str] | None = None, timeout: float = 60.0) -> str:
    """``docker ARGS`` (its stdout); a failure raises with its stderr."""
    done = subprocess.run(
        ["docker", *args], capture_output=True, text=True, env=env, timeout=timeout, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"docker {' '.join(args)} exited {done.returncode}: {done.stderr}")
    return done.stdout


def compose_command(project: str | None = None) -> list[str]:
    """``docker compose -f docker-compose.yml [-p PROJECT]``, once Compose v2 answers."""
    if shutil.which("docker") is None:
        unavailable("the docker command", "not on PATH")
    try:
        version = docker("compose", "version", "--short")
    except (RuntimeError, subprocess.TimeoutExpired) as error:
        unavailable("Docker Compose v2", str(error))
    if not version.strip().lstrip("v").startswith("2."):
        unavailable("Docker Compose v2", f"docker compose is {version.strip()}")
    return ["compose", "-f", str(COMPOSE_FILE), *(["-p", project] if project else [])]


def engine_version() -> str:
    """The Docker engine's version, once it answers."""
    try:
        return docker("version", "--format", "{{.Server.Version}}").strip()
    except (RuntimeError, subprocess.TimeoutExpired) as error:
        unavailable("a Docker engine", str(error))
