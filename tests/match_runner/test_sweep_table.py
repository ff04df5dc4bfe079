"""sweep.csv: one row per recorded run with every criterion, failed runs with their error."""

from __future__ import annotations

import csv
from pathlib import Path

from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.result import RunResult
from match_runner.sweep.table import COLUMNS, ResultTable, write_csv
from tests.support.sweep_rows import criteria


def test_the_csv_has_every_criterion_and_a_row_per_run(tmp_path: Path) -> None:
    runs = SweepPlan(k_values=(1.0,), o_min_values=(25.0,), runs_per_cell=1, baseline_runs=1).runs()
    results = [
        RunResult(runs[0], "ok", wall_seconds=130.5, criteria=criteria(5, 1, 4, 0), run_dir="r0"),
        RunResult(runs[1], "failed", error="robots not attached\nsee agent-*.out", attempts=2),
    ]
    path = tmp_path / "sweep.csv"
    assert write_csv(path, results) == 2
    with path.open() as source:
        rows = list(csv.DictReader(source))
    assert tuple(rows[0]) == COLUMNS
    for name in ("Zr", "Zw", "Lr", "Lw", "Pz", "Pl", "P", "Rz", "Rl", "acc_Z", "acc_L"):
        assert name in COLUMNS
    ok, failed = rows
    assert (ok["kind"], ok["k"], ok["o_min"], ok["seed"], ok["status"]) == (
        "grid", "1.0", "25.0", "1", "ok"
    )  # fmt: skip
    assert (ok["Zr"], ok["Zw"], ok["Pz"], ok["Pl"], ok["P"], ok["Rz"]) == (
        "5", "1", "13", "20", "33", "6"
    )  # fmt: skip
    assert float(ok["acc_Z"]) == 5 / 6 and ok["wall_seconds"] == "130.5"
    assert (failed["kind"], failed["k"], failed["status"], failed["attempts"]) == (
        "baseline", "", "failed", "2"
    )  # fmt: skip
    assert failed["error"] == "robots not attached" and failed["P"] == ""


def test_the_table_pools_over_k_and_over_o_min_and_keeps_the_baseline_apart() -> None:
    plan = SweepPlan(
        k_values=(0.0, 1.0), o_min_values=(0.0, 50.0), runs_per_cell=2, baseline_runs=3
    )
    results = [RunResult(s, "ok", criteria={"P": s.index}) for s in plan.runs()] + [
        RunResult(plan.runs()[0], "failed")
    ]
    t = ResultTable(results)
    assert t.cell("P", 1.0, 0.0) == [4, 5]
    assert t.by_o_min("P", 50.0) == [2, 3, 6, 7]
    assert t.by_k("P", 0.0) == [0, 1, 2, 3]
    assert t.baseline("P") == [8, 9, 10]
    assert len(t.ok) == 11
