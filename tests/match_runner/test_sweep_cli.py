"""``rcll sweep``'s options and errors, and its report from recorded results (no matches)."""

from __future__ import annotations

import csv
from pathlib import Path

from click.testing import CliRunner

from match_runner.sweep.cli import sweep
from match_runner.sweep.folder import SweepFolder
from match_runner.sweep.plan import SweepPlan
from tests.support.sweep_rows import results, thesis_like


def _run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(sweep, list(args))
    return result.exit_code, result.output


def test_bad_options_are_refused_in_one_line(tmp_path: Path) -> None:
    folder = str(tmp_path / "s")
    code, out = _run("--sweep-dir", folder, "--k", "0,half")
    assert code == 2 and "--k: comma-separated numbers, not '0,half'" in out
    code, out = _run("--sweep-dir", folder, "--k", "2")
    assert code == 2 and "k is a decay factor between 0 and 1" in out
    code, out = _run("--sweep-dir", folder, "--cluster", "localhost:8786")
    assert code == 2 and "an address like tcp://HOST:8786" in out
    code, out = _run("--sweep-dir", folder, "--port-base", "60000", "--runs", "300")
    assert code == 2 and "the plan's ports reach" in out
    code, out = _run("--sweep-dir", folder, "--report-only")
    assert code == 2 and "is not a sweep folder" in out
    assert not (tmp_path / "s").exists()


def test_a_changed_plan_is_refused_with_what_changed(tmp_path: Path) -> None:
    SweepFolder(tmp_path).open(SweepPlan(runs_per_cell=2))
    code, out = _run("--sweep-dir", str(tmp_path), "--runs", "3", "--workers", "1")
    assert code == 2 and "another plan (runs_per_cell: 2 -> 3)" in out


def test_the_report_of_a_finished_sweep_is_written_from_its_results(tmp_path: Path) -> None:
    plan = SweepPlan(runs_per_cell=4, baseline_runs=4)
    folder = SweepFolder(tmp_path)
    folder.open(plan)
    for result in results(plan, thesis_like):
        folder.record(result)
    code, out = _run("--sweep-dir", str(tmp_path), "--report-only")
    assert code == 0, out
    assert "40 of 40 runs done, 0 failed" in out and "| 7.5 |" in out
    with (tmp_path / "sweep.csv").open() as source:
        assert len(list(csv.DictReader(source))) == 40
    assert len(list((tmp_path / "figures").glob("fig7_*.png"))) == 12
    # with every run done, a rerun plays nothing and reports again
    code, out = _run("--sweep-dir", str(tmp_path), "--runs", "4", "--baseline-runs", "4")
    assert code == 0 and "40 done, 0 to play" in out


def test_a_partly_done_sweep_reports_what_it_has_and_says_how_to_go_on(tmp_path: Path) -> None:
    plan = SweepPlan(runs_per_cell=4, baseline_runs=4)
    folder = SweepFolder(tmp_path)
    folder.open(plan)
    for result in results(plan, thesis_like)[:10]:
        folder.record(result)
    code, out = _run("--sweep-dir", str(tmp_path), "--report-only")
    assert code == 1 and "10 of 40 runs done" in out and "rerun the same command" in out
    assert "no value of" in out  # findings on cells without runs have no data
