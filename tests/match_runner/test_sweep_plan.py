"""The sweep's plan (grid, seeds, baseline), its ports, and what makes a sweep resumable."""

from __future__ import annotations

from pathlib import Path

import pytest

from match_runner.sweep.folder import PlanChanged, SweepFolder
from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.result import RunResult
from match_runner.sweep.run import PORT_SPAN, RunOptions, match_settings


def test_the_default_plan_is_the_thesis_experiment() -> None:
    runs = SweepPlan().runs()
    grid = [r for r in runs if not r.is_baseline]
    assert len(runs) == 110 and len(grid) == 90
    cells = {(r.k, r.o_min) for r in grid}
    assert cells == {(k, o) for k in (0.0, 0.5, 1.0) for o in (0.0, 25.0, 50.0)}
    assert all(sum((r.k, r.o_min) == c for r in grid) == 10 for c in cells)
    baseline = [r for r in runs if r.is_baseline]
    assert len(baseline) == 20 and {r.scheduler for r in baseline} == {"random"}
    assert all(r.k is None and r.o_min is None for r in baseline)


def test_every_run_has_its_own_seed_and_id_in_plan_order() -> None:
    runs = SweepPlan(first_seed=7).runs()
    assert [r.seed for r in runs] == list(range(7, 7 + 110))
    assert [r.index for r in runs] == list(range(110))
    assert len({r.run_id for r in runs}) == 110
    assert runs[0].run_id == "k0-omin0-run01" and runs[-1].run_id == "baseline-run20"
    assert runs[13].run_id == "k0-omin25-run04"


def test_parallel_runs_never_share_a_port() -> None:
    plan = SweepPlan()
    options = RunOptions(Path("/tmp/s"), port_base=10000)
    used: set[int] = set()
    for spec in plan.runs():
        p = match_settings(plan, spec, options).ports
        ports = {p.refbox_tcp, *p.public, *p.cyan, *p.magenta, p.robots, *p.teamservers}
        base = options.port_base_of(spec)
        assert all(base < port < base + PORT_SPAN for port in ports)
        assert not ports & used
        used |= ports


def test_a_run_plays_exploration_only_with_its_scheduler_and_parameters() -> None:
    plan = SweepPlan(teams=2, robots=2, exploration_time=30.0)
    runs = plan.runs()
    options = RunOptions(Path("/tmp/s"))
    cell = match_settings(plan, runs[50], options)
    assert cell.phases == ("exploration",) and cell.exploration_time == 30.0 and cell.lockstep
    assert cell.seed == runs[50].seed and cell.run_dir == Path("/tmp/s/runs") / runs[50].run_id
    assert [(t.color, t.scheduler, t.k, t.o_min, t.robots) for t in cell.teams] == [
        ("cyan", "exploration", 0.5, 50.0, 2),
        ("magenta", "exploration", 0.5, 50.0, 2),
    ]
    baseline = match_settings(plan, runs[-1], options)
    assert {t.scheduler for t in baseline.teams} == {"random"}


@pytest.mark.parametrize(
    "changes",
    [{"k_values": (0.0, 0.0)}, {"k_values": (1.5,)}, {"o_min_values": ()}, {"robots": 0},
     {"runs_per_cell": 0, "baseline_runs": 0}, {"teams": 3}, {"exploration_time": 0.0}],
)  # fmt: skip
def test_a_bad_plan_is_refused(changes: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        SweepPlan(**changes)  # type: ignore[arg-type]


def test_a_resumed_folder_plays_only_runs_not_finished_and_retries_failed_ones(
    tmp_path: Path,
) -> None:
    plan = SweepPlan(k_values=(0.5,), o_min_values=(0.0, 25.0), runs_per_cell=2, baseline_runs=1)
    folder = SweepFolder(tmp_path / "sweep")
    folder.open(plan)
    runs = plan.runs()
    assert folder.pending(plan) == runs
    folder.record(RunResult(runs[0], "ok", criteria={"P": 3}))
    folder.record(RunResult(runs[1], "failed", error="port 10080 (cyan) is already in use"))
    assert folder.record(RunResult(runs[2], "interrupted")) is None
    again = SweepFolder(tmp_path / "sweep")
    again.open(plan)
    assert again.pending(plan) == runs[1:]
    retried = again.record(RunResult(runs[1], "ok"))
    assert retried is not None and retried.attempts == 2
    assert again.pending(plan) == runs[2:]
    assert [r.spec for r in again.results_of(plan)] == runs[:2]


def test_a_changed_plan_for_an_existing_folder_is_refused_naming_the_change(
    tmp_path: Path,
) -> None:
    SweepFolder(tmp_path).open(SweepPlan(runs_per_cell=2))
    with pytest.raises(PlanChanged, match=r"runs_per_cell: 2 -> 3"):
        SweepFolder(tmp_path).open(SweepPlan(runs_per_cell=3))
    SweepFolder(tmp_path).open(SweepPlan(runs_per_cell=2))  # the same plan resumes


def test_opening_a_folder_clears_an_old_stop_request(tmp_path: Path) -> None:
    folder = SweepFolder(tmp_path)
    folder.open(SweepPlan())
    folder.request_stop()
    assert folder.stop_file.exists()
    folder.open(SweepPlan())
    assert not folder.stop_file.exists()
