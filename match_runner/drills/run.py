"""Robustness drills: a seeded match with one fault injected, and the same match without it
(``rcll drill``). The faults are in ``faults.py``, the drills in ``specs.py``, the reading of
what happened in ``rows.py``; ``run_drill`` is the shell that plays both matches.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from match_runner.drills.cpu_wait import CpuWaitHook
from match_runner.drills.faults import (
    Crash,
    CrashHook,
    Delay,
    LinkCut,
    LinkCutHook,
    LossyChannels,
    RefboxCrashHook,
    SlowLinks,
    refbox_link_proxy,
)
from match_runner.drills.link_rows import link_cut_row, refbox_restart_row, slow_link_row
from match_runner.drills.rows import (
    decisions,
    log_entries,
    lossy_row,
    robot_crash_row,
    tasks,
    teamserver_crash_row,
)
from match_runner.drills.specs import DrillSpec
from match_runner.match.match import Match, MatchError, MatchHook
from match_runner.match.progress import MatchProgress
from match_runner.match.settings import MatchSettings


async def run_drill(
    spec: DrillSpec,
    settings: MatchSettings,
    on_progress: Callable[[str, MatchProgress], None] | None = None,
    stop: asyncio.Event | None = None,
    baseline: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Play the match without and with the fault (same seed, folders ``baseline`` and
    ``fault`` in ``settings.run_dir``); the drill's table row. ``on_progress`` gets the
    match's label and progress at each look; ``stop`` ends a match early; ``baseline``, the
    summary of the same match played before without a fault, saves playing it again."""

    def shown(label: str) -> Callable[[MatchProgress], None] | None:
        return None if on_progress is None else lambda p: on_progress(label, p)

    base_settings = dataclasses.replace(settings, run_dir=settings.run_dir / "baseline")
    fault_settings = dataclasses.replace(settings, run_dir=settings.run_dir / "fault")
    if baseline is None:
        baseline = await Match(base_settings, on_progress=shown("baseline"), stop=stop).play()
    cpu = CpuWaitHook()  # wall-time bounds are judged less the processes' wait for a CPU
    hooks: list[MatchHook] = [cpu]
    fault = spec.fault
    lossy: LossyChannels | None = None
    slow: SlowLinks | None = None
    cut: LinkCutHook | None = None
    team = settings.team(spec.color)
    robots = team.robots if team is not None else 0
    if isinstance(fault, Crash):
        hook = (
            RefboxCrashHook(fault, color=spec.color, robots=robots)
            if fault.target == "refbox"
            else CrashHook(fault)
        )
        hooks.append(hook)
    elif isinstance(fault, Delay):
        slow = SlowLinks(settings.ports, fault)
        await slow.start()
    elif isinstance(fault, LinkCut):
        cut = LinkCutHook(fault, refbox_link_proxy(settings.ports))
        await cut.proxy.start()
        hooks.append(cut)
    else:
        lossy = LossyChannels(settings.ports, settings.udp_host, fault)
        fault_settings = dataclasses.replace(
            fault_settings, ports=lossy.team_ports, emulator_ports=lossy.emulator_ports
        )
        await lossy.start()
    match = Match(fault_settings, on_progress=shown("fault"), stop=stop, hooks=hooks)
    if slow is not None:
        slow.apply(match)
    if cut is not None:
        cut.apply(match)
    try:
        faulted = await match.play()
    finally:
        if lossy is not None:
            lossy.close()
        if slow is not None:
            await slow.close()
        if cut is not None:
            await cut.proxy.close()
    for label, summary in (("baseline", baseline), ("fault", faulted)):
        if not summary["played"]:
            raise MatchError(f"the {label} match was not played: {summary['stopped_because']}")
    run = fault_settings.run_dir
    color = spec.color
    team_log = log_entries(run / f"teamserver-{color}.log.jsonl")
    store = run / f"teamserver-{color}.sqlite"
    if lossy is not None:
        row = lossy_row(spec, store, faulted, baseline, lossy.stats())
    elif slow is not None:
        # the baseline's own folder: a baseline given by the caller was played elsewhere
        base_dir = Path(baseline.get("run_dir", base_settings.run_dir))
        base_store = base_dir / f"teamserver-{color}.sqlite"
        row = slow_link_row(
            spec, team_log, decisions(store), tasks(store), faulted, baseline,
            tasks(base_store) if base_store.exists() else None, slow.proxy.connections,
        )  # fmt: skip
    elif cut is not None:
        row = link_cut_row(
            spec, cut, log_entries(run / "simulator.log.jsonl"), faulted, baseline, cpu.wait
        )
    elif isinstance(hook, RefboxCrashHook):
        row = refbox_restart_row(
            spec, hook, log_entries(run / "refbox.log.jsonl"),
            log_entries(run / "simulator.log.jsonl"), match.referee.connects,
            match.referee.restores, match.referee.view.reports, faulted, baseline, cpu.wait,
        )  # fmt: skip
    elif spec.name.startswith("robot-crash"):
        row = robot_crash_row(
            spec, hook, team_log, decisions(store), tasks(store), faulted, baseline
        )
    else:
        row = teamserver_crash_row(spec, hook, team_log, store, faulted, baseline, robots, cpu.wait)
    (settings.run_dir / "drill.json").write_text(json.dumps(row, indent=2))
    return row
