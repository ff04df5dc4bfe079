"""The results of a sweep as a table: one row per run, the criteria of the team under test.

``sweep.csv`` has the columns of ``COLUMNS``; a failed run has its status and error and empty
criteria. ``ResultTable`` answers the grouped questions the figures and findings ask
(the values of a criterion per cell, pooled over k or over O_min, or of the baseline).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from match_runner.sweep.result import CRITERIA, EXTRA, RunResult

COLUMNS = (
    "run_id", "kind", "scheduler", "k", "o_min", "run", "seed", "status", "attempts",
    "wall_seconds", *CRITERIA, *EXTRA, "error", "run_dir",
)  # fmt: skip


def row_of(result: RunResult) -> dict[str, Any]:
    """The CSV row of one result (criteria empty unless the run is ok)."""
    s = result.spec
    row: dict[str, Any] = {
        "run_id": s.run_id,
        "kind": "baseline" if s.is_baseline else "grid",
        "scheduler": s.scheduler,
        "k": s.k,
        "o_min": s.o_min,
        "run": s.run,
        "seed": s.seed,
        "status": result.status,
        "attempts": result.attempts,
        "wall_seconds": result.wall_seconds,
        "error": (result.error or "").splitlines()[0] if result.error else None,
        "run_dir": result.run_dir,
    }
    for name in (*CRITERIA, *EXTRA):
        row[name] = result.criteria.get(name) if result.status == "ok" else None
    return row


def write_csv(path: Path, results: Iterable[RunResult]) -> int:
    """Write ``sweep.csv``; the number of rows."""
    rows = [row_of(r) for r in results]
    with path.open("w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return len(rows)


class ResultTable:
    """The ok runs of a sweep, grouped the ways the thesis groups them."""

    def __init__(self, results: Iterable[RunResult]) -> None:
        self.ok = [r for r in results if r.status == "ok"]
        self.grid = [r for r in self.ok if not r.spec.is_baseline]
        self.baseline_runs = [r for r in self.ok if r.spec.is_baseline]

    @staticmethod
    def _values(results: Iterable[RunResult], criterion: str) -> list[float | None]:
        return [r.criteria.get(criterion) for r in results]

    def cell(self, criterion: str, k: float, o_min: float) -> list[float | None]:
        return self._values(
            (r for r in self.grid if (r.spec.k, r.spec.o_min) == (k, o_min)), criterion
        )

    def by_o_min(self, criterion: str, o_min: float) -> list[float | None]:
        """Pooled over k, as figures 7.3-7.5, 7.9 and 7.11."""
        return self._values((r for r in self.grid if r.spec.o_min == o_min), criterion)

    def by_k(self, criterion: str, k: float) -> list[float | None]:
        """Pooled over O_min, as figures 7.6-7.8, 7.10 and 7.12."""
        return self._values((r for r in self.grid if r.spec.k == k), criterion)

    def baseline(self, criterion: str) -> list[float | None]:
        return self._values(self.baseline_runs, criterion)
