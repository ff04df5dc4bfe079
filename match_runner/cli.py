"""``python -m match_runner``: every command of the match runner in one group (``rcll`` loads the
same commands one by one, see ``rcll_cli``)."""

from __future__ import annotations

import click

from match_runner.drills.cli import drill
from match_runner.drills.relay_cli import relay
from match_runner.flood.cli import flood
from match_runner.match.cli import match
from match_runner.match.sim_cli import sim
from match_runner.sweep.cli import sweep


@click.group(help="Run the framework's processes together.")
def main_group() -> None:
    pass


main_group.add_command(sim)
main_group.add_command(match)
main_group.add_command(relay)
main_group.add_command(drill)
main_group.add_command(flood)
main_group.add_command(sweep)


def main() -> None:
    main_group(prog_name="python -m match_runner")
