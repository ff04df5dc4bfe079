"""Settings from file, environment and command line; the CLI entry points."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from rcll_cli import cli
from teamserver.settings import load_settings
from tests.conftest import UNIT


def test_defaults_run_a_local_match() -> None:
    s = load_settings()
    assert (s.team_name, s.color, s.key, s.scheduler, s.k, s.o_min) == (
        "Carologistics", "cyan", "randomkey", "exploration", 0.5, 25.0,
    )  # fmt: skip
    assert (s.public_send, s.public_recv, s.team_ports, s.robot_listen_port) == (
        4445,
        4444,
        (4446, 4441),
        4460,
    )
    assert (
        s.store == "sqlite+aiosqlite:///teamserver-cyan.sqlite" and s.match == "Carologistics-cyan"
    )
    magenta = load_settings(color="magenta")
    assert magenta.team_ports == (4447, 4442) and magenta.robot_listen_port == 4461


def test_file_then_environment_then_command_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = tmp_path / "team.yaml"
    config.write_text("team_name: Solidus\ncolor: magenta\nk: 0.0\no_min: 50\nscheduler: random\n")
    s = load_settings(config)
    assert (s.team_name, s.color, s.k, s.o_min, s.scheduler) == (
        "Solidus",
        "magenta",
        0.0,
        50.0,
        "random",
    )
    monkeypatch.setenv("RCLL_TEAMSERVER_O_MIN", "25")
    assert load_settings(config).o_min == 25.0
    assert load_settings(config, o_min=0.0).o_min == 0.0
    with pytest.raises(ValueError):
        load_settings(k=1.5)


def test_rcll_teamserver_and_python_m_teamserver_show_their_options() -> None:
    result = CliRunner().invoke(cli, ["teamserver", "--help"])
    assert result.exit_code == 0 and "--o-min" in result.output and "--store-url" in result.output
    done = subprocess.run(
        [sys.executable, "-m", "teamserver", "--help"],
        capture_output=True,
        text=True,
        timeout=30 * UNIT,
    )
    assert done.returncode == 0 and "--scheduler" in done.stdout


def test_bad_settings_exit_with_a_message(tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["teamserver", "--k", "3"])
    assert result.exit_code == 2 and "error" in result.output
    result = CliRunner().invoke(cli, ["teamserver", "--public", "nonsense"])
    assert result.exit_code != 0


@pytest.mark.parametrize(
    ("args", "host"),
    [([], "127.0.0.1"), (["--bind", "::"], "::"), (["--bind", "0.0.0.0"], "0.0.0.0")],
)
def test_the_robot_server_binds_loopback_unless_bind_says_otherwise(
    args: list[str], host: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    import teamserver.cli as ts_cli

    seen: list[str] = []

    def run_loop(coroutine: Any) -> None:
        seen.append(coroutine.cr_frame.f_locals["settings"].robot_host)
        coroutine.close()

    monkeypatch.setattr(ts_cli, "run_loop", run_loop)
    result = CliRunner().invoke(cli, ["teamserver", *args])
    assert result.exit_code == 0, result.output
    assert seen == [host]
