"""The ``rcll`` command: one entry point whose subcommands live in the packages that own them.

Subcommands are loaded lazily by import path, so ``rcll wire ...`` does not import the
simulator, and no process package has to import another's.
"""

from __future__ import annotations

import importlib

import click

#: subcommand name -> "module:attribute" of a click command or group
SUBCOMMANDS: dict[str, str] = {
    "wire": "wireformat.cli:wire",
    "refbox": "refbox_emulator.cli:refbox",
    "referee": "refbox_emulator.referee:referee",
    "simulator": "physics_sim.cli:simulator",
    "sim": "match_runner.match.sim_cli:sim",
    "match": "match_runner.match.cli:match",
    "drill": "match_runner.drills.cli:drill",
    "relay": "match_runner.drills.relay_cli:relay",
    "flood": "match_runner.flood.cli:flood",
    "sweep": "match_runner.sweep.cli:sweep",
    "teamserver": "teamserver.cli:teamserver",
    "agent": "robot_agent.cli:agent",
}


class LazyGroup(click.Group):
    """A click group that imports each subcommand only when it is used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(SUBCOMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        target = SUBCOMMANDS.get(cmd_name)
        if target is None:
            return None
        module_name, _, attribute = target.partition(":")
        command = getattr(importlib.import_module(module_name), attribute)
        if not isinstance(command, click.Command):
            raise TypeError(f"{target} is not a click command")
        return command


@click.group(
    cls=LazyGroup, help="RCLL multi-robot framework: wire tools, simulation and team software."
)
@click.version_option(package_name="rcll-fleet")
def cli() -> None:
    pass


def main() -> None:
    cli(prog_name="rcll")
