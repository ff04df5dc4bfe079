"""``rcll sweep`` / ``python -m match_runner sweep``: the thesis's experiment (sections 7.1-7.3)."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import click
from tqdm import tqdm

from match_runner.match.options import AGENT_MODULE, LOG_LEVEL
from match_runner.sweep.folder import PlanChanged, SweepFolder
from match_runner.sweep.leftovers import kill_leftovers
from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.report import write_report
from match_runner.sweep.result import RunResult
from match_runner.sweep.run import RunOptions

EXIT_NOT_DONE, EXIT_INTERRUPTED = 1, 130


def _floats(text: str, name: str) -> tuple[float, ...]:
    try:
        return tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise click.BadParameter(f"{name}: comma-separated numbers, not {text!r}") from None


@contextmanager
def _cluster(workers: int, address: str | None) -> Iterator[str]:
    if address is not None:
        yield address
        return
    from match_runner.sweep.executor import local_cluster  # dask only when a sweep plays

    with local_cluster(workers) as local:
        yield local


@click.command(
    name="sweep",
    help="Reproduce the thesis's experiment (sections 7.1-7.3): every (k, O_min) of the grid "
    "with --runs runs, plus --baseline-runs runs of the random scheduler, each a fresh match "
    "(exploration only) with its own seed and ports, played in parallel worker processes or on a "
    "dask.distributed cluster. Rerun the same command with the same --sweep-dir to resume: "
    "finished runs are kept, unfinished and failed ones are played again. Writes sweep.csv, "
    "figures/fig7_*.png and findings.md (our medians next to the thesis's findings).",
)
@click.option(
    "--sweep-dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("runs/sweep"),
    show_default=True,
    help="Sweep folder: plan, results, one match folder per run, CSV, figures.",
)
@click.option(
    "--k",
    "k_text",
    default="0,0.5,1",
    show_default=True,
    help="Decay factors k of the grid, comma-separated.",
)
@click.option(
    "--o-min",
    "o_min_text",
    default="0,25,50",
    show_default=True,
    help="Report thresholds O_min of the grid, comma-separated.",
)
@click.option(
    "--runs",
    "runs_per_cell",
    type=click.IntRange(min=0),
    default=10,
    show_default=True,
    help="Runs per (k, O_min) cell.",
)
@click.option(
    "--baseline-runs",
    type=click.IntRange(min=0),
    default=20,
    show_default=True,
    help="Runs of the random baseline scheduler.",
)
@click.option(
    "--first-seed",
    type=int,
    default=1,
    show_default=True,
    help="Seed of the first run; run i of the plan plays seed first-seed + i.",
)
@click.option(
    "--teams",
    type=click.IntRange(1, 2),
    default=1,
    show_default=True,
    help="1: cyan alone; 2: a magenta opponent with the same scheduler (the criteria are cyan's).",
)
@click.option(
    "--robots",
    type=click.IntRange(min=1),
    default=3,
    show_default=True,
    help="Robots per team (the thesis's N = 3).",
)
@click.option(
    "--exploration-time",
    type=click.FloatRange(min=0, min_open=True),
    default=240.0,
    show_default=True,
    help="Game seconds of exploration per run.",
)
@click.option(
    "--lockstep/--paced",
    default=True,
    show_default=True,
    help="Lockstep: the world waits for every robot, so a run's outcome depends "
    "little on machine load; paced: --speed.",
)
@click.option(
    "--speed",
    type=click.FloatRange(min=0),
    default=1.0,
    show_default=True,
    help="With --paced: game seconds per wall second (0: as fast as possible).",
)
@AGENT_MODULE
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=2,
    show_default=True,
    help="Local worker processes, each playing one match at a time.",
)
@click.option(
    "--cluster",
    "address",
    help="Address of a dask.distributed scheduler (tcp://HOST:PORT) to run the "
    "matches on instead of local workers (start its workers with --nthreads 1).",
)
@click.option(
    "--port-base",
    type=click.IntRange(1024, 60000),
    default=10000,
    show_default=True,
    help="Run i of the plan moves every port of its match to base + 30 i.",
)
@click.option(
    "--startup-timeout",
    type=click.FloatRange(min=1),
    default=60.0,
    show_default=True,
    help="Wall seconds each start step of a match may take.",
)
@LOG_LEVEL
@click.option(
    "--report-only",
    is_flag=True,
    help="Play nothing: write the CSV, figures and findings of the folder's results.",
)
def sweep(
    sweep_dir: Path,
    k_text: str,
    o_min_text: str,
    runs_per_cell: int,
    baseline_runs: int,
    first_seed: int,
    teams: int,
    robots: int,
    exploration_time: float,
    lockstep: bool,
    speed: float,
    agent_module: str,
    workers: int,
    address: str | None,
    port_base: int,
    startup_timeout: float,
    log_level: str,
    report_only: bool,
) -> None:
    folder = SweepFolder(sweep_dir)
    if report_only:
        try:
            plan = folder.stored_plan()
        except FileNotFoundError as error:
            raise click.UsageError(str(error)) from None
        sys.exit(_report(plan, folder, interrupted=False))
    if address is not None and not address.startswith(("tcp://", "tls://", "inproc://")):
        raise click.BadParameter(f"--cluster: an address like tcp://HOST:8786, not {address!r}")
    last_port = (
        port_base
        + 30
        * (
            len(_floats(k_text, "--k")) * len(_floats(o_min_text, "--o-min")) * runs_per_cell
            + baseline_runs
        )
        + 30
    )
    if last_port > 65535:
        raise click.BadParameter(f"--port-base {port_base}: the plan's ports reach {last_port}")
    try:
        plan = SweepPlan(
            k_values=_floats(k_text, "--k"),
            o_min_values=_floats(o_min_text, "--o-min"),
            runs_per_cell=runs_per_cell,
            baseline_runs=baseline_runs,
            first_seed=first_seed,
            teams=teams,
            robots=robots,
            exploration_time=exploration_time,
            lockstep=lockstep,
            speed=speed,
            agent_module=agent_module,
        )
        folder.open(plan)
    except PlanChanged as error:
        raise click.UsageError(str(error)) from None
    except ValueError as error:
        raise click.BadParameter(str(error)) from None
    options = RunOptions(sweep_dir.resolve(), port_base, startup_timeout, log_level)
    sys.exit(_play(plan, folder, options, workers, address))


def _play(
    plan: SweepPlan, folder: SweepFolder, options: RunOptions, workers: int, address: str | None
) -> int:
    total, pending = len(plan.runs()), len(folder.pending(plan))
    where = address or f"{workers} local worker process{'es' if workers > 1 else ''}"
    click.echo(
        f"sweep folder {folder.root}: {total} runs, {total - pending} done, {pending} to play "
        f"on {where}; Ctrl-C stops (rerun the same command to resume)"
    )
    interrupted = False
    if pending:
        bar = tqdm(
            total=total,
            initial=total - pending,
            unit="run",
            desc="sweep",
            dynamic_ncols=True,
            file=sys.stderr,
        )
        failed = [0]

        def on_result(result: RunResult) -> None:
            if result.status == "interrupted":
                return
            failed[0] += result.status == "failed"
            bar.update(1)
            bar.set_postfix_str(f"failed {failed[0]}; last: {result.line()}")
            bar.write(result.line())

        from match_runner.sweep.executor import execute

        try:
            with _cluster(workers, address) as cluster_address:
                execute(cluster_address, plan, folder, options, on_result)
        except KeyboardInterrupt:
            interrupted = True
        except OSError as error:
            bar.close()
            click.echo(f"error: no dask scheduler at {address}: {error}", err=True)
            return EXIT_NOT_DONE
        finally:
            bar.close()
        interrupted = interrupted or folder.stop_file.exists()
        folder.stop_file.unlink(missing_ok=True)
        if address is None:  # runs of workers that died unstopped, on this machine
            killed = [p for s in folder.pending(plan) for p in kill_leftovers(folder.run_dir(s))]
            if killed:
                click.echo(f"killed {len(killed)} processes left by unfinished runs", err=True)
    return _report(plan, folder, interrupted)


def _report(plan: SweepPlan, folder: SweepFolder, interrupted: bool) -> int:
    report = write_report(plan, folder)
    click.echo(report.findings_text)
    click.echo(
        f"{report.ok} of {report.total} runs done, {report.failed} failed; "
        f"{report.csv}, {len(report.figures)} figures in {report.figures[0].parent}, "
        f"{report.findings}"
    )
    if interrupted:
        click.echo("interrupted: rerun the same command to resume", err=True)
        return EXIT_INTERRUPTED
    if report.ok < report.total:
        click.echo(
            f"{report.total - report.ok} runs not done (failed ones: see their error in "
            f"sweep.csv); rerun the same command to play them",
            err=True,
        )
        return EXIT_NOT_DONE
    return 0
