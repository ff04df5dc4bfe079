"""A sweep's folder, and what makes a sweep resumable.

    plan.json                the plan; a rerun with another plan is refused
    results/<run_id>.json    one per run that ended (ok or failed), written atomically
    runs/<run_id>/           the match folder of each run (logs, stores, summary.json)
    STOP                     present while a stop is requested: runs end early, unrecorded

A run is finished when its result says ``ok``; every other run (never started, interrupted,
failed) is pending and is played on the next start with the same folder.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from match_runner.sweep.plan import RunSpec, SweepPlan
from match_runner.sweep.result import RunResult


class PlanChanged(ValueError):
    """The folder holds another sweep's plan."""


class SweepFolder:
    """The files of one sweep."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.plan_file = root / "plan.json"
        self.results = root / "results"
        self.runs = root / "runs"
        self.stop_file = root / "STOP"

    def open(self, plan: SweepPlan) -> None:
        """Create the folder for ``plan``, or check that it already holds ``plan``."""
        if self.plan_file.exists():
            stored = SweepPlan.from_dict(json.loads(self.plan_file.read_text()))
            changes = stored.differences(plan)
            if changes:
                raise PlanChanged(
                    f"{self.root} holds a sweep with another plan ({'; '.join(changes)}); "
                    "rerun with the same options to resume it, or choose a new --sweep-dir"
                )
        else:
            self.root.mkdir(parents=True, exist_ok=True)
            _write_atomic(self.plan_file, json.dumps(plan.to_dict(), indent=2))
        self.results.mkdir(exist_ok=True)
        self.runs.mkdir(exist_ok=True)
        self.stop_file.unlink(missing_ok=True)

    def stored_plan(self) -> SweepPlan:
        """The plan of an existing sweep folder."""
        if not self.plan_file.exists():
            raise FileNotFoundError(f"{self.root} is not a sweep folder (no plan.json)")
        return SweepPlan.from_dict(json.loads(self.plan_file.read_text()))

    def run_dir(self, spec: RunSpec) -> Path:
        return self.runs / spec.run_id

    def _result_file(self, spec: RunSpec) -> Path:
        return self.results / f"{spec.run_id}.json"

    def result(self, spec: RunSpec) -> RunResult | None:
        path = self._result_file(spec)
        if not path.exists():
            return None
        return RunResult.from_dict(json.loads(path.read_text()))

    def results_of(self, plan: SweepPlan) -> list[RunResult]:
        """The recorded result of every run of ``plan`` that has one, in plan order."""
        return [r for spec in plan.runs() if (r := self.result(spec)) is not None]

    def pending(self, plan: SweepPlan) -> list[RunSpec]:
        """The runs still to play: no result yet, or a failed one."""
        return [s for s in plan.runs() if (r := self.result(s)) is None or r.status != "ok"]

    def record(self, result: RunResult) -> RunResult | None:
        """Keep an ended run's result (counting its attempts); an interrupted one is not kept."""
        if result.status == "interrupted":
            return None
        before = self.result(result.spec)
        counted = result.with_attempts(1 + (before.attempts if before is not None else 0))
        _write_atomic(self._result_file(result.spec), json.dumps(counted.to_dict(), indent=2))
        return counted

    def request_stop(self) -> None:
        """Ask every run of this sweep to end now (workers that share this folder see it)."""
        self.stop_file.touch()


def _write_atomic(path: Path, text: str) -> None:
    """Write via a temporary file and a rename: an interrupted write leaves no half file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
