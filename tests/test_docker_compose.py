"""docker-compose.yml is valid and runs what the project ships (no Docker engine in CI: the file
is parsed, checked against the Compose rules it uses, and every command is parsed by the CLI)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
import pytest
import yaml

from rcll_cli import cli

ROOT = Path(__file__).resolve().parent.parent
COMPOSE = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
SERVICES: dict[str, Any] = COMPOSE["services"]
KNOWN_KEYS = {
    "build", "image", "network_mode", "volumes", "command", "stop_signal", "healthcheck",
    "depends_on", "profiles", "environment", "ports",
}  # fmt: skip


def test_two_services_from_one_image_on_the_host_network() -> None:
    assert {"refbox", "simulator"} <= set(SERVICES)
    images = {s["image"] for s in SERVICES.values()}
    assert len(images) == 1
    for name, service in SERVICES.items():
        assert set(service) <= KNOWN_KEYS, f"{name}: unknown keys {set(service) - KNOWN_KEYS}"
        assert service["build"]["context"] == "."
        assert (ROOT / service["build"]["dockerfile"]).is_file()
        # host networking: the refbox's loopback broadcasts reach the host and other services
        assert service["network_mode"] == "host"
        assert all(isinstance(a, str) for a in service["command"])
    assert SERVICES["simulator"]["depends_on"]["refbox"]["condition"] == "service_healthy"


@pytest.mark.parametrize("name", sorted(SERVICES))
def test_every_command_is_a_valid_rcll_invocation(name: str) -> None:
    args = SERVICES[name]["command"]
    group_ctx = cli.make_context("rcll", list(args), resilient_parsing=False)
    sub_name, sub_cmd, sub_args = cli.resolve_command(group_ctx, list(args))
    assert sub_cmd is not None, f"{name}: unknown subcommand {sub_name}"
    try:
        sub_cmd.make_context(sub_name or "", list(sub_args), parent=group_ctx)
    except click.UsageError as error:  # pragma: no cover - the assertion message is the point
        pytest.fail(f"{name}: {error}")


def test_dockerfile_copies_existing_paths_and_installs_the_project() -> None:
    lines = (ROOT / "Dockerfile").read_text().splitlines()
    copies = [line.split()[1:-1] for line in lines if line.startswith("COPY")]
    for sources in copies:
        for source in sources:
            assert (ROOT / source).exists(), source
    packages = {Path(s[0]).name for s in copies if len(s) == 1 and (ROOT / s[0]).is_dir()}
    assert {"wireformat", "field_model", "refbox_emulator", "physics_sim", "rcll_cli"} <= packages
    assert any(line.startswith("RUN pip install") for line in lines)
    assert any(line.startswith("ENTRYPOINT") and "rcll" in line for line in lines)
