"""One run of a sweep, as a worker plays it: a fresh ``Match`` (fresh processes) in the run's own
folder, with its own seed and its own ports, exploration only. ``play_run`` is what a worker
process (local or on a dask cluster) is given; it returns the run's result and never raises
for a match that could not be played (that is a ``failed`` result)."""

from __future__ import annotations

import asyncio
import contextlib
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from match_runner.match.match import Match, MatchError
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.processes.ports import Ports
from match_runner.sweep.leftovers import kill_leftovers
from match_runner.sweep.plan import RunSpec, SweepPlan
from match_runner.sweep.result import RunResult

#: ports a match uses above its base (``Ports.offset``: base+1 .. base+21), rounded up
PORT_SPAN = 30
STOP_POLL = 0.5  # wall seconds between looks for the sweep's STOP file
TEAM_UNDER_TEST = "cyan"


@dataclass(frozen=True)
class RunOptions:
    """How runs are executed (not part of the plan: a resume may change them)."""

    sweep_dir: Path
    port_base: int = 10000
    startup_timeout: float = 60.0
    log_level: str = "info"

    def port_base_of(self, spec: RunSpec) -> int:
        """Each run of the plan its own ports, so that parallel runs on one host never share."""
        return self.port_base + PORT_SPAN * spec.index


def match_settings(plan: SweepPlan, spec: RunSpec, options: RunOptions) -> MatchSettings:
    """The match of one run. The baseline's k and O_min are the runner's defaults, unused by
    the random scheduler; with two teams, magenta plays the same scheduler as cyan."""
    knobs: dict[str, Any] = {"scheduler": spec.scheduler, "robots": plan.robots}
    if spec.k is not None and spec.o_min is not None:
        knobs.update(k=spec.k, o_min=spec.o_min)
    teams = [TeamEntry("Carologistics", "cyan", **knobs)]
    if plan.teams == 2:
        teams.append(TeamEntry("GRIPS", "magenta", key="grips-key", **knobs))
    return MatchSettings(
        run_dir=options.sweep_dir / "runs" / spec.run_id,
        teams=tuple(teams),
        seed=spec.seed,
        speed=plan.speed,
        lockstep=plan.lockstep,
        phases=("exploration",),
        exploration_time=plan.exploration_time,
        ports=Ports.offset(options.port_base_of(spec)),
        agent_module=plan.agent_module,
        startup_timeout=options.startup_timeout,
        log_level=options.log_level,
    )


def play_run(plan: SweepPlan, spec: RunSpec, options: RunOptions) -> RunResult:
    """Play one run to its end (blocking: its own event loop); its result."""
    stop_file = options.sweep_dir / "STOP"
    if stop_file.exists():
        return RunResult(spec, "interrupted")
    settings = match_settings(plan, spec, options)
    if settings.run_dir.exists():  # an earlier, unfinished attempt
        kill_leftovers(settings.run_dir)
        shutil.rmtree(settings.run_dir)
    started = time.monotonic()
    try:
        summary = asyncio.run(_play(settings, stop_file))
    except MatchError as error:
        return RunResult(
            spec,
            "failed",
            error=str(error),
            wall_seconds=round(time.monotonic() - started, 1),
            run_dir=str(settings.run_dir),
        )
    if not summary["played"]:
        return RunResult(spec, "interrupted", error=str(summary["stopped_because"]))
    return RunResult(
        spec,
        "ok",
        wall_seconds=summary["wall_seconds"],
        criteria=summary["teams"][TEAM_UNDER_TEST]["exploration"],
        run_dir=str(settings.run_dir),
    )


async def _play(settings: MatchSettings, stop_file: Path) -> dict[str, Any]:
    stop = asyncio.Event()

    async def watch() -> None:
        while not stop_file.exists():
            await asyncio.sleep(STOP_POLL)
        stop.set()

    watcher = asyncio.create_task(watch())
    try:
        return await Match(settings, stop=stop).play()
    finally:
        watcher.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await watcher
