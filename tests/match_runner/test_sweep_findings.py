"""Our medians next to the thesis's findings, from hand-made results (no processes)."""

from __future__ import annotations

from match_runner.sweep.findings import FINDINGS, findings_table
from match_runner.sweep.plan import RunSpec, SweepPlan
from match_runner.sweep.table import ResultTable
from tests.support.sweep_rows import results, thesis_like

PLAN = SweepPlan(runs_per_cell=4, baseline_runs=4)


def verdicts(plan: SweepPlan, counts: object) -> dict[str, str]:
    table = ResultTable(results(plan, counts))  # type: ignore[arg-type]
    return {f"{f.figure} {f.thesis}": f.judge(plan, table).verdict for f in FINDINGS}


def test_every_finding_holds_in_a_world_made_as_the_thesis_describes_it() -> None:
    seen = verdicts(PLAN, thesis_like)
    assert set(seen.values()) == {"holds"}, seen


def test_findings_against_the_baseline_fail_when_the_baseline_is_better() -> None:
    def strong_baseline(spec: RunSpec) -> tuple[int, int, int, int]:
        return (6, 0, 6, 0) if spec.is_baseline else thesis_like(spec)

    failing = {name for name, v in verdicts(PLAN, strong_baseline).items() if v != "holds"}
    assert failing == {
        "7.3 (sec.) higher median P than the baseline for almost all parameters",
        "7.3 (sec.) less variance of P than the baseline",
        "7.11/7.12 with the right parameters P has a higher median and smaller quartiles",
    }


def test_directions_fail_when_they_are_reversed() -> None:
    def reversed_o_min(spec: RunSpec) -> tuple[int, int, int, int]:
        if spec.is_baseline or spec.o_min == 25:
            return thesis_like(spec)
        mirrored = {0.0: 50.0, 50.0: 0.0}[spec.o_min]  # type: ignore[index]
        return thesis_like(RunSpec(spec.index, "", spec.scheduler, spec.k, mirrored, spec.run, 0))

    seen = verdicts(PLAN, reversed_o_min)
    assert seen["7.3 acc_Z increases with increasing O_min"] == "does not hold"
    assert seen["7.4 O_min = 0: almost every time all six machines reported"] == "does not hold"
    assert seen["7.4 O_min = 50: reporting six zones is an outlying value"] == "does not hold"


def test_a_finding_about_a_value_the_plan_lacks_has_no_data() -> None:
    plan = SweepPlan(
        k_values=(0.0, 1.0), o_min_values=(0.0, 50.0), runs_per_cell=4, baseline_runs=4
    )
    seen = verdicts(plan, thesis_like)
    assert seen["7.5 the highest P_z are achieved with O_min = 25"] == "no data"
    assert seen["conclusion best with k between 0.5 and 1 and O_min = 25"] == "no data"
    assert seen["7.3 acc_Z increases with increasing O_min"] == "holds"


def test_the_table_names_figure_finding_our_figures_and_verdict() -> None:
    text = findings_table(PLAN, ResultTable(results(PLAN, thesis_like)))
    assert "| figure | thesis | ours | verdict |" in text
    assert "36 grid runs, 4 baseline runs" in text
    row = next(line for line in text.splitlines() if line.startswith("| 7.3 | acc_Z"))
    assert "median O_min=0: 0.67, O_min=25: 1.00, O_min=50: 1.00 | holds |" in row
    assert len([line for line in text.splitlines() if line.startswith("| 7")]) >= 12
