"""``rcll drill NAME``: a robustness drill, the seeded match with and without one fault."""

from __future__ import annotations

import asyncio
import datetime
import json
import signal
import sys
from pathlib import Path
from typing import Any

import click

from match_runner.drills.rows import table
from match_runner.drills.run import run_drill
from match_runner.drills.specs import DRILLS, DrillSpec
from match_runner.match.match import MatchError
from match_runner.match.options import PORT_BASE
from match_runner.match.progress import MatchProgress
from match_runner.match.settings import MatchSettings, Phase, TeamEntry
from match_runner.processes.ports import Ports

NAMES = sorted(DRILLS)


@click.command(
    name="drill",
    help="Run a robustness drill: the same seeded match without and with one fault injected "
    "(a process killed and restarted, lossy UDP channels, a link cut or delayed), then print the "
    "drill table: fault, when, detection and recovery time (game seconds; wall seconds for the "
    "referee-box drills, whose game clock restarts or stands), points with and without the "
    f"fault, what was lost, and the drill's checks. NAME is one of: {', '.join(NAMES)}, or "
    "'all'. Exit 1 when a check fails or a match could not be played.",
)
@click.argument("name", type=click.Choice([*NAMES, "all"]))
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of both matches.")
@click.option("--fixture", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              help="Fixed game (YAML/JSON) instead of --seed.")  # fmt: skip
@click.option("--lockstep/--paced", default=True, show_default=True,
              help="The world waits for every robot, or runs at --speed.")  # fmt: skip
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Game seconds per wall second with --paced.")  # fmt: skip
@click.option("--robots", type=click.IntRange(1, 6), default=3, show_default=True,
              help="Robots of the one team (cyan).")  # fmt: skip
@click.option("--exploration-time", type=float, default=None,
              help="Game seconds of exploration [the rules' 240].")  # fmt: skip
@click.option("--production-time", type=float, default=200.0, show_default=True,
              help="Game seconds of production, for drills in production.")  # fmt: skip
@click.option("--run-dir", type=click.Path(file_okay=False, path_type=Path),
              help="Folder of the drill [runs/drill-<name>-<date>-<time>].")  # fmt: skip
@PORT_BASE
def drill(
    name: str, seed: int, fixture: Path | None, lockstep: bool, speed: float, robots: int,
    exploration_time: float | None, production_time: float, run_dir: Path | None,
    port_base: int,
) -> None:  # fmt: skip
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    root = run_dir or Path("runs") / f"drill-{name}-{stamp}"
    rows = []
    failed = False
    for drill_name in NAMES if name == "all" else [name]:
        spec = DRILLS[drill_name]
        phases: tuple[Phase, ...] = (
            ("exploration",) if spec.phase == "exploration" else ("exploration", "production")
        )
        settings = MatchSettings(
            run_dir=root / drill_name if name == "all" else root,
            teams=(TeamEntry("Carologistics", "cyan", robots=robots),),
            seed=seed, fixture=fixture, speed=speed, lockstep=lockstep, phases=phases,
            exploration_time=exploration_time,
            production_time=production_time if "production" in phases else None,
            ports=Ports.offset(port_base),
        )  # fmt: skip
        click.echo(f"drill {drill_name}: {spec.what}; folder {settings.run_dir}", err=True)
        try:
            row = asyncio.run(_run(spec, settings))
        except MatchError as error:
            click.echo(f"drill {drill_name}: a match could not be played: {error}", err=True)
            failed = True
            continue
        rows.append(row)
        failed = failed or not all(row["checks"].values())
    if rows:
        click.echo(table(rows))
        (root / "drills.json").write_text(json.dumps(rows, indent=2))
    sys.exit(1 if failed else 0)


async def _run(spec: DrillSpec, settings: MatchSettings) -> dict[str, Any]:
    """One drill with a status line every 10 s and Ctrl-C handling."""
    last = [float("-inf")]

    def progress(label: str, view: MatchProgress) -> None:
        now = asyncio.get_running_loop().time()
        if now - last[0] >= 10.0:
            last[0] = now
            click.echo(f"  {spec.name} {label}: {view.line()}", err=True)

    stop = asyncio.Event()  # Ctrl-C: the match stops its processes (as rcll match does)
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    return await run_drill(spec, settings, on_progress=progress, stop=stop)
