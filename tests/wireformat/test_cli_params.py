"""The command-line value types every command shares: HOST:PORT and TEAM=KEY."""

from __future__ import annotations

import click
import pytest
from click.testing import CliRunner

from wireformat.cli_params import ENDPOINT, TEAM_KEY, EndpointParam, parse_endpoint, parse_team_key


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("localhost:4444", ("localhost", 4444)),
        ("10.0.0.2:1", ("10.0.0.2", 1)),
        ("[::1]:4444", ("::1", 4444)),
        (":4450", ("127.0.0.1", 4450)),
    ],
)
def test_endpoints(text: str, expected: tuple[str, int]) -> None:
    assert parse_endpoint(text) == expected


@pytest.mark.parametrize("text", ["localhost", "host:", "host:port", "host:0", "host:65536"])
def test_bad_endpoints(text: str) -> None:
    with pytest.raises(ValueError, match="HOST:PORT"):
        parse_endpoint(text)


def test_team_keys() -> None:
    assert parse_team_key("Carologistics=randomkey") == ("Carologistics", "randomkey")
    assert parse_team_key("Solidus=a=b") == ("Solidus", "a=b")
    assert parse_team_key("Solidus=") == ("Solidus", "")  # plaintext
    for bad in ("Solidus", "=key"):
        with pytest.raises(ValueError, match="TEAM=KEY"):
            parse_team_key(bad)


def test_as_click_options() -> None:
    @click.command()
    @click.option("--refbox", type=EndpointParam("localhost"), default="localhost:4444")
    @click.option("--to", type=ENDPOINT, required=False)
    @click.option("--team-key", "keys", type=TEAM_KEY, multiple=True)
    def cmd(
        refbox: tuple[str, int], to: tuple[str, int] | None, keys: tuple[tuple[str, str]]
    ) -> None:
        click.echo(repr((refbox, to, dict(keys))))

    runner = CliRunner()
    done = runner.invoke(cmd, ["--team-key", "A=x", "--team-key", "B=y", "--to", ":5"])
    assert done.exit_code == 0, done.output
    assert done.output.strip() == repr(
        (("localhost", 4444), ("127.0.0.1", 5), {"A": "x", "B": "y"})
    )
    bad = runner.invoke(cmd, ["--refbox", "nowhere"])
    assert bad.exit_code == 2 and "wants HOST:PORT, got 'nowhere'" in bad.output
    bad = runner.invoke(cmd, ["--team-key", "nokey"])
    assert bad.exit_code == 2 and "wants TEAM=KEY" in bad.output
