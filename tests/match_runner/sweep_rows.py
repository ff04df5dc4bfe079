"""Hand-made sweep results for the unit tests: criteria from a function of the run."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from match_runner.sweep.plan import RunSpec, SweepPlan
from match_runner.sweep.result import RunResult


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
