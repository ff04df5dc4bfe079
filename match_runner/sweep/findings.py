"""Our results next to the thesis's findings (sections 7.2 and 7.3).

The thesis gives no numbers, only directions (``spec/thesis-notes.md`` section 1.3), so each
finding is a check of that direction on our medians (means where the thesis speaks of means):
it holds, does not hold, or there is no data (a value of the grid not in the plan, or no ok
runs). Where a finding's words need a threshold, the one chosen is stated in its check:
"almost the same" is within 3 points (one correct zone report), "almost 1.0" is at least 0.9,
"almost all" is all cells but at most one, "increases" is never lower from one value to the
next and higher at the end.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.stats import BoxStats, box_stats, is_outlier
from match_runner.sweep.table import ResultTable

Verdict = Literal["holds", "does not hold", "no data"]
ALMOST_SAME_POINTS = 3.0
ALMOST_ONE = 0.9


class NoData(LookupError):
    """A finding needs a value the sweep does not have."""


@dataclass(frozen=True)
class Outcome:
    ours: str
    verdict: Verdict


@dataclass(frozen=True)
class Finding:
    figure: str
    thesis: str
    check: Callable[[SweepPlan, ResultTable], tuple[str, bool]]

    def judge(self, plan: SweepPlan, table: ResultTable) -> Outcome:
        try:
            ours, holds = self.check(plan, table)
        except NoData as missing:
            return Outcome(str(missing), "no data")
        return Outcome(ours, "holds" if holds else "does not hold")


# -- helpers -------------------------------------------------------------------------------
def _stats(values: list[float | None], what: str) -> BoxStats:
    stats = box_stats(values)
    if stats is None:
        raise NoData(f"no value of {what}")
    return stats


def _value(values: Sequence[float], wanted: float, name: str) -> float:
    if wanted not in values:
        raise NoData(f"{name} = {wanted:g} is not in the plan")
    return wanted


def _increases(series: list[float]) -> bool:
    return all(b >= a for a, b in itertools.pairwise(series)) and series[-1] > series[0]


def _two_values(plan: SweepPlan, over: str) -> None:
    """A direction over k (O_min) needs at least two values of it."""
    values = plan.o_min_values if over == "o_min" else plan.k_values
    if len(values) < 2:
        raise NoData(f"a direction over {'O_min' if over == 'o_min' else 'k'} needs two values")


def _fmt(values: Sequence[float], names: Sequence[float], label: str) -> str:
    return ", ".join(f"{label}={n:g}: {v:.2f}" for n, v in zip(names, values, strict=True))


def _medians_over(plan: SweepPlan, t: ResultTable, criterion: str, over: str) -> list[float]:
    _two_values(plan, over)
    if over == "o_min":
        return [_stats(t.by_o_min(criterion, o), f"{criterion} at O_min={o:g}").median
                for o in plan.o_min_values]  # fmt: skip
    return [_stats(t.by_k(criterion, k), f"{criterion} at k={k:g}").median for k in plan.k_values]


def _cells_median(
    plan: SweepPlan, t: ResultTable, criterion: str
) -> dict[tuple[float, float], BoxStats]:
    return {(k, o): _stats(t.cell(criterion, k, o), f"{criterion} at k={k:g}, O_min={o:g}")
            for k, o in plan.cells}  # fmt: skip


# -- the findings --------------------------------------------------------------------------
def _o_min_matters_more(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    _two_values(plan, "o_min")
    _two_values(plan, "k")
    over_o = [_stats(t.by_o_min("acc_Z", o), "acc_Z").mean for o in plan.o_min_values]
    over_k = [_stats(t.by_k("acc_Z", k), "acc_Z").mean for k in plan.k_values]
    spread_o, spread_k = max(over_o) - min(over_o), max(over_k) - min(over_k)
    return (
        f"range of mean acc_Z over O_min {spread_o:.2f}, over k {spread_k:.2f}",
        spread_o > spread_k,
    )


def _k_small_per_o_min(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    _two_values(plan, "o_min")
    _two_values(plan, "k")
    cells = {c: s.mean for c, s in _cells_median(plan, t, "acc_Z").items()}
    per_o = [max(cells[(k, o)] for k in plan.k_values) - min(cells[(k, o)] for k in plan.k_values)
             for o in plan.o_min_values]  # fmt: skip
    pooled = [_stats(t.by_o_min("acc_Z", o), "acc_Z").mean for o in plan.o_min_values]
    spread_o = max(pooled) - min(pooled)
    text = f"largest range over k at one O_min {max(per_o):.2f}; range over O_min {spread_o:.2f}"
    return text, max(per_o) < spread_o


def _increases_over(
    criterion: str, over: str
) -> Callable[[SweepPlan, ResultTable], tuple[str, bool]]:
    def check(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
        medians = _medians_over(plan, t, criterion, over)
        names = plan.o_min_values if over == "o_min" else plan.k_values
        label = "O_min" if over == "o_min" else "k"
        return "median " + _fmt(medians, names, label), _increases(medians)

    return check


def _all_six_at_o_min_0(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    o = _value(plan.o_min_values, 0.0, "O_min")
    s = _stats(t.by_o_min("Rz", o), "R_Z at O_min=0")
    return f"R_Z at O_min=0: median {s.median:g}, outliers {list(s.outliers)}", s.median == 6


def _six_outlying_at_o_min_50(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    o = _value(plan.o_min_values, 50.0, "O_min")
    s = _stats(t.by_o_min("Rz", o), "R_Z at O_min=50")
    text = f"R_Z at O_min=50: median {s.median:g}, quartiles {s.q1:g}-{s.q3:g}"
    return text, is_outlier(6.0, s.median, s.iqr)


def _highest_pz_at_25(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    _value(plan.o_min_values, 25.0, "O_min")
    boxes = {o: _stats(t.by_o_min("Pz", o), f"P_z at O_min={o:g}") for o in plan.o_min_values}
    best = {o: max((s.high, *s.outliers)) for o, s in boxes.items()}
    text = "highest P_z " + _fmt(list(best.values()), list(best), "O_min")
    return text, best[25.0] >= max(best.values())


def _pz_50_like_25(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    _value(plan.o_min_values, 25.0, "O_min")
    _value(plan.o_min_values, 50.0, "O_min")
    s25, s50 = _stats(t.by_o_min("Pz", 25.0), "P_z"), _stats(t.by_o_min("Pz", 50.0), "P_z")
    text = (f"median P_z {s25.median:g} (25) / {s50.median:g} (50); upper quartile "
            f"{s25.q3:g} / {s50.q3:g}")  # fmt: skip
    return text, abs(s50.median - s25.median) <= ALMOST_SAME_POINTS and s50.q3 <= s25.q3


def _rz_falls_with_k(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    medians = _medians_over(plan, t, "Rz", "k")
    return "median " + _fmt(medians, plan.k_values, "k"), medians[-1] < medians[0]


def _pz_best_for_high_k(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    medians = _medians_over(plan, t, "Pz", "k")
    best = max(medians)
    at = [k for k, m in zip(plan.k_values, medians, strict=True) if m == best]
    return "median " + _fmt(medians, plan.k_values, "k"), all(0.5 <= k <= 1.0 for k in at)


def _lights_almost_right(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    medians = [s.median for s in _cells_median(plan, t, "acc_L").values()]
    return f"lowest cell median acc_L {min(medians):.2f}", min(medians) >= ALMOST_ONE


def _pl_like_pz(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    def best(criterion: str, over: str) -> set[float]:
        medians = _medians_over(plan, t, criterion, over)
        names = plan.o_min_values if over == "o_min" else plan.k_values
        return {n for n, m in zip(names, medians, strict=True) if m == max(medians)}

    pairs = {over: (best("Pl", over), best("Pz", over)) for over in ("o_min", "k")}
    text = "; ".join(
        f"highest median over {o}: P_l at {_names(a)}, P_z at {_names(b)}"
        for o, (a, b) in pairs.items()
    )
    return text, all(a & b for a, b in pairs.values())


def _names(values: set[float]) -> str:
    return "/".join(f"{v:g}" for v in sorted(values))


def _better_than_baseline(
    criterion: str, spread: bool
) -> Callable[[SweepPlan, ResultTable], tuple[str, bool]]:
    def check(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
        base = _stats(t.baseline(criterion), f"baseline {criterion}")
        cells = _cells_median(plan, t, criterion)
        if spread:
            wins = sum(s.iqr < base.iqr for s in cells.values())
            what = f"IQR of {criterion} below the baseline's ({base.iqr:g})"
        else:
            wins = sum(s.median > base.median for s in cells.values())
            what = f"median {criterion} above the baseline's ({base.median:g})"
        return f"{what} in {wins} of {len(cells)} cells", wins >= len(cells) - 1

    return check


def _best_configuration_stable(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    o = _value(plan.o_min_values, 25.0, "O_min")
    best = [r for r in t.grid if r.spec.o_min == o and r.spec.k is not None and r.spec.k >= 0.5]
    s = _stats([r.criteria.get("P") for r in best], "P at k>=0.5, O_min=25")
    base = _stats(t.baseline("P"), "baseline P")
    text = (f"P at k in [0.5, 1], O_min=25: median {s.median:g}, IQR {s.iqr:g}; baseline "
            f"{base.median:g}, IQR {base.iqr:g}")  # fmt: skip
    return text, s.median > base.median and s.iqr < base.iqr


def _best_cell(plan: SweepPlan, t: ResultTable) -> tuple[str, bool]:
    _value(plan.o_min_values, 25.0, "O_min")
    medians = {c: s.median for c, s in _cells_median(plan, t, "P").items()}
    top = max(medians.values())
    best = [c for c, m in medians.items() if m == top]
    text = f"highest median P {top:g} at " + ", ".join(f"k={k:g}/O_min={o:g}" for k, o in best)
    return text, any(o == 25.0 and 0.5 <= k <= 1.0 for k, o in best)


FINDINGS = (
    Finding("7.1", "O_min has a strong influence on mean acc_Z, k not such a big one",
            _o_min_matters_more),
    Finding("7.2", "the influence of k on mean acc_Z is very small", _k_small_per_o_min),
    Finding("7.3", "acc_Z increases with increasing O_min", _increases_over("acc_Z", "o_min")),
    Finding("7.4", "O_min = 0: almost every time all six machines reported", _all_six_at_o_min_0),
    Finding("7.4", "O_min = 50: reporting six zones is an outlying value",
            _six_outlying_at_o_min_50),
    Finding("7.5", "the highest P_z are achieved with O_min = 25", _highest_pz_at_25),
    Finding("7.5", "median P_z at O_min = 50 almost that at 25, more points not very likely",
            _pz_50_like_25),
    Finding("7.6", "a higher k leads to a better acc_Z", _increases_over("acc_Z", "k")),
    Finding("7.7", "R_Z suggests k around 0.5 (read: R_Z falls as k rises)", _rz_falls_with_k),
    Finding("7.8", "a reasonable k for P_z is between 0.5 and 1.0", _pz_best_for_high_k),
    Finding("7.9/7.10", "light accuracy almost 1.0, independent of the parameters",
            _lights_almost_right),
    Finding("7.9/7.10", "P_l behaves like P_z", _pl_like_pz),
    Finding("7.3 (sec.)", "higher median P than the baseline for almost all parameters",
            _better_than_baseline("P", spread=False)),
    Finding("7.3 (sec.)", "less variance of P than the baseline", _better_than_baseline("P", True)),
    Finding("7.11/7.12", "with the right parameters P has a higher median and smaller quartiles",
            _best_configuration_stable),
    Finding("conclusion", "best with k between 0.5 and 1 and O_min = 25", _best_cell),
)  # fmt: skip


def findings_table(plan: SweepPlan, table: ResultTable) -> str:
    """The findings as a Markdown table: figure, the thesis's finding, our figures, verdict."""
    lines = [
        f"Our medians ({len(table.grid)} grid runs, {len(table.baseline_runs)} baseline runs) "
        "next to the thesis's findings (sections 7.2 and 7.3).",
        "",
        "| figure | thesis | ours | verdict |",
        "|---|---|---|---|",
    ]
    for finding in FINDINGS:
        outcome = finding.judge(plan, table)
        lines.append(
            f"| {finding.figure} | {finding.thesis} | {outcome.ours} | {outcome.verdict} |"
        )
    return "\n".join(lines) + "\n"
