"""The figures of the thesis's chapter 7 (figures 7.1-7.12) from a sweep's results, as PNGs.

7.1 is the mean acc_Z of every (k, O_min) cell, 7.2 the mean acc_Z over O_min with one line
per k; 7.3-7.12 are box plots (``sweep_stats``: red median, blue quartile box, black whiskers
over the values that are not outliers, red plus for outliers measured from the median), pooled
over k (over O_min) where the x axis is O_min (k). Where the thesis draws the baseline, its
median is a red and its quartiles are blue dotted lines across the plot. Only this module
imports matplotlib (with the Agg backend: no display needed).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from match_runner.sweep.plan import SweepPlan
from match_runner.sweep.stats import BoxStats, box_stats
from match_runner.sweep.table import ResultTable

LABELS = {"acc_Z": "acc_Z", "Rz": "R_Z", "Pz": "P_z", "Pl": "P_l", "P": "P"}


@dataclass(frozen=True)
class BoxFigure:
    """One of the box-plot figures 7.3-7.12."""

    number: str
    criterion: str
    over: Literal["o_min", "k"]
    baseline: bool

    @property
    def file_name(self) -> str:
        return f"fig{self.number.replace('.', '_')}-{self.criterion}-over-{self.over}.png"


BOX_FIGURES = (
    BoxFigure("7.3", "acc_Z", "o_min", False),
    BoxFigure("7.4", "Rz", "o_min", True),
    BoxFigure("7.5", "Pz", "o_min", True),
    BoxFigure("7.6", "acc_Z", "k", False),
    BoxFigure("7.7", "Rz", "k", True),
    BoxFigure("7.8", "Pz", "k", True),
    BoxFigure("7.9", "Pl", "o_min", True),
    BoxFigure("7.10", "Pl", "k", True),
    BoxFigure("7.11", "P", "o_min", True),
    BoxFigure("7.12", "P", "k", True),
)
MEAN_GRID_FILE = "fig7_1-mean-acc_Z-grid.png"
MEAN_LINES_FILE = "fig7_2-mean-acc_Z-over-o_min.png"


def write_figures(plan: SweepPlan, table: ResultTable, folder: Path) -> list[Path]:
    """Write every figure into ``folder``; the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = [_mean_grid(plan, table, folder / MEAN_GRID_FILE)]
    written.append(_mean_lines(plan, table, folder / MEAN_LINES_FILE))
    written.extend(_box_figure(plan, table, f, folder / f.file_name) for f in BOX_FIGURES)
    return written


def _mean(values: list[float | None]) -> float:
    stats = box_stats(values)
    return float("nan") if stats is None else stats.mean


def _mean_grid(plan: SweepPlan, table: ResultTable, path: Path) -> Path:
    means = [[_mean(table.cell("acc_Z", k, o)) for o in plan.o_min_values] for k in plan.k_values]
    fig, ax = plt.subplots(figsize=(5, 4))
    image = ax.imshow(means, cmap="viridis", vmin=0.0, vmax=1.0, origin="lower")
    for i, row in enumerate(means):
        for j, value in enumerate(row):
            ax.text(j, i, "-" if value != value else f"{value:.2f}", ha="center", va="center",
                    color="black")  # fmt: skip
    ax.set_xticks(range(len(plan.o_min_values)), [f"{o:g}" for o in plan.o_min_values])
    ax.set_yticks(range(len(plan.k_values)), [f"{k:g}" for k in plan.k_values])
    ax.set_xlabel("O_min")
    ax.set_ylabel("k")
    ax.set_title(f"Fig. 7.1: mean acc_Z ({plan.runs_per_cell} run(s) per cell)")
    fig.colorbar(image, ax=ax)
    return _save(fig, path)


def _mean_lines(plan: SweepPlan, table: ResultTable, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5, 4))
    for k in plan.k_values:
        ax.plot(plan.o_min_values, [_mean(table.cell("acc_Z", k, o)) for o in plan.o_min_values],
                marker="o", label=f"k = {k:g}")  # fmt: skip
    ax.set_xlabel("O_min")
    ax.set_ylabel("mean acc_Z")
    ax.set_title("Fig. 7.2: mean acc_Z over O_min")
    ax.legend()
    return _save(fig, path)


def _box_figure(plan: SweepPlan, table: ResultTable, figure: BoxFigure, path: Path) -> Path:
    if figure.over == "o_min":
        groups = [(f"{o:g}", table.by_o_min(figure.criterion, o)) for o in plan.o_min_values]
        xlabel, pooled = "O_min", "k"
    else:
        groups = [(f"{k:g}", table.by_k(figure.criterion, k)) for k in plan.k_values]
        xlabel, pooled = "k", "O_min"
    fig, ax = plt.subplots(figsize=(5, 4))
    boxes = [(label, s) for label, values in groups if (s := box_stats(values)) is not None]
    if boxes:
        ax.bxp([_bxp(label, s) for label, s in boxes], positions=range(len(boxes)),
               medianprops={"color": "red"}, boxprops={"color": "blue"},
               flierprops={"marker": "+", "markeredgecolor": "red"})  # fmt: skip
    if figure.baseline:
        base = box_stats(table.baseline(figure.criterion))
        if base is not None:
            _baseline_lines(ax, base)
    name = LABELS[figure.criterion]
    ax.set_xlabel(xlabel)
    ax.set_ylabel(name)
    ax.set_title(f"Fig. {figure.number}: {name} over {xlabel} (pooled over {pooled})")
    return _save(fig, path)


def _bxp(label: str, s: BoxStats) -> dict[str, object]:
    return {"label": label, "med": s.median, "q1": s.q1, "q3": s.q3, "whislo": s.low,
            "whishi": s.high, "fliers": list(s.outliers)}  # fmt: skip


def _baseline_lines(ax: Axes, base: BoxStats) -> None:
    ax.axhline(base.median, color="red", linestyle=":", label="baseline median")
    ax.axhline(base.q1, color="blue", linestyle=":", label="baseline quartiles")
    ax.axhline(base.q3, color="blue", linestyle=":")
    ax.legend(fontsize="small")


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
