"""What a sweep leaves besides its runs: ``sweep.csv``, ``figures/fig7_*.png`` and
``findings.md`` (our medians next to the thesis's findings), written from the folder's results."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from match_runner.sweep.findings import findings_table
from match_runner.sweep.folder import SweepFolder
from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.table import ResultTable, write_csv


@dataclass(frozen=True)
class SweepReport:
    csv: Path
    figures: list[Path]
    findings: Path
    findings_text: str
    ok: int
    failed: int
    total: int


def write_report(plan: SweepPlan, folder: SweepFolder) -> SweepReport:
    """Write the CSV, the figures and the findings of every result recorded so far."""
    results = folder.results_of(plan)
    csv_path = folder.root / "sweep.csv"
    write_csv(csv_path, results)
    table = ResultTable(results)
    from match_runner.sweep.plots import write_figures  # matplotlib only when drawing

    figures = write_figures(plan, table, folder.root / "figures")
    text = findings_table(plan, table)
    findings = folder.root / "findings.md"
    findings.write_text(text)
    return SweepReport(
        csv=csv_path,
        figures=figures,
        findings=findings,
        findings_text=text,
        ok=len(table.ok),
        failed=sum(r.status == "failed" for r in results),
        total=len(plan.runs()),
    )
