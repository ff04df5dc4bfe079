"""Hand-made sweep results for the unit tests: criteria from a function of the run, and one such
function under which the thesis's findings hold."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from match_runner.sweep.plan import RunSpec, SweepPlan
from match_runner.sweep.result import RunResult

#: Zr, Zw, Lr, Lw of the four baseline runs
BASELINE = [(2, 2, 2, 1), (5, 1, 5, 0), (3, 3, 3, 1), (1, 1, 1, 0)]  # P 8, 38, 14, 6


def criteria(zr: int, zw: int, lr: int, lw: int) -> dict[str, Any]:
    """The criteria of section 7.1.2 from the four counts, as summary.json has them."""
    rz, rl = zr + zw, lr + lw
    pz, pl = 3 * zr - 2 * zw, 5 * lr - 4 * lw
    return {
        "Zr": zr, "Zw": zw, "Lr": lr, "Lw": lw, "Pz": pz, "Pl": pl, "P": pz + pl,
        "Rz": rz, "Rl": rl, "acc_Z": zr / rz if rz else None, "acc_L": lr / rl if rl else None,
        "refbox_points": max(pz + pl, 0), "all_reported_at": None,
    }  # fmt: skip


def results(
    plan: SweepPlan, counts: Callable[[RunSpec], tuple[int, int, int, int]]
) -> list[RunResult]:
    """An ok result for every run of ``plan`` with the counts ``counts(spec)``."""
    return [
        RunResult(spec, "ok", wall_seconds=1.0, criteria=criteria(*counts(spec)))
        for spec in plan.runs()
    ]


def thesis_like(spec: RunSpec) -> tuple[int, int, int, int]:
    """Zr, Zw, Lr, Lw of a world where the thesis's findings hold: a higher O_min reports fewer
    zones, more of them right; a higher k a little more accurate and a little fewer reports."""
    if spec.is_baseline:
        return BASELINE[spec.run - 1]
    k, o, last = spec.k, spec.o_min, spec.run == 4
    if o == 0:
        zr, zw = (5, 1) if k == 1 else (4, 2)
    elif o == 25:
        reported = 5 if k == 1 or last else 6
        zr, zw = (reported - 1, 1) if k == 0 else (reported, 0)
    else:
        zr, zw = (6, 0) if k == 0 and last else (5, 0)  # six zones once: an outlier
    lw = 1 if k == 0 and last else 0  # k = 0 keeps a wrong light now and then
    return zr, zw, zr - lw, lw
