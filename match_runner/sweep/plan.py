"""The plan of a sweep: the thesis's experiment (section 7.1) as a list of runs.

The grid is k x O_min with ``runs_per_cell`` runs each, followed by ``baseline_runs`` runs of the
random scheduler. Every run has its own seed (``first_seed`` + its index in the plan), so every
run plays a different field, as the thesis's randomly placed machines did. A ``SweepPlan``
defines the experiment (what a resumed sweep must not change); how it is executed (workers,
ports, timeouts) is not part of it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

Scheduler = Literal["exploration", "random"]
THESIS_K = (0.0, 0.5, 1.0)
THESIS_O_MIN = (0.0, 25.0, 50.0)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a fresh match with its own seed."""

    index: int
    run_id: str
    scheduler: Scheduler
    k: float | None  # None for the baseline, which has no k and no O_min
    o_min: float | None
    run: int  # 1-based number of the run within its cell (or the baseline)
    seed: int

    @property
    def is_baseline(self) -> bool:
        return self.scheduler == "random"

    def label(self) -> str:
        """A short name for progress lines: ``k=0.5 O_min=25 #3`` or ``baseline #7``."""
        if self.is_baseline:
            return f"baseline #{self.run}"
        return f"k={self.k:g} O_min={self.o_min:g} #{self.run}"


@dataclass(frozen=True)
class SweepPlan:
    """The experiment; the defaults are the thesis's (90 grid runs and 20 baseline runs)."""

    k_values: tuple[float, ...] = THESIS_K
    o_min_values: tuple[float, ...] = THESIS_O_MIN
    runs_per_cell: int = 10
    baseline_runs: int = 20
    first_seed: int = 1
    teams: int = 1
    robots: int = 3
    exploration_time: float = 240.0
    lockstep: bool = True
    speed: float = 1.0  # game seconds per wall second when not in lockstep (0: fastest)
    agent_module: str = "robot_agent"

    def __post_init__(self) -> None:
        if not self.k_values or not self.o_min_values:
            raise ValueError("the grid needs at least one k and one O_min")
        if len(set(self.k_values)) != len(self.k_values):
            raise ValueError(f"k values repeat: {self.k_values}")
        if len(set(self.o_min_values)) != len(self.o_min_values):
            raise ValueError(f"O_min values repeat: {self.o_min_values}")
        if any(not 0.0 <= k <= 1.0 for k in self.k_values):
            raise ValueError(f"k is a decay factor between 0 and 1: {self.k_values}")
        if any(o < 0 for o in self.o_min_values):
            raise ValueError(f"O_min is a count, 0 or more: {self.o_min_values}")
        if self.runs_per_cell < 0 or self.baseline_runs < 0:
            raise ValueError("run counts are 0 or more")
        if self.runs_per_cell + self.baseline_runs == 0:
            raise ValueError("a sweep needs at least one run")
        if self.teams not in (1, 2):
            raise ValueError("a match has one or two teams")
        if self.robots < 1:
            raise ValueError("a team needs at least one robot to explore")
        if self.exploration_time <= 0:
            raise ValueError("the exploration time is positive")

    @property
    def cells(self) -> list[tuple[float, float]]:
        """The grid's (k, O_min) pairs, k outer."""
        return [(k, o) for k in self.k_values for o in self.o_min_values]

    def runs(self) -> list[RunSpec]:
        """Every run, grid first (cell by cell), then the baseline; seeds in plan order."""
        specs: list[RunSpec] = []
        for k, o_min in self.cells:
            for n in range(1, self.runs_per_cell + 1):
                run_id = f"k{k:g}-omin{o_min:g}-run{n:02d}"
                specs.append(self._spec(len(specs), run_id, "exploration", k, o_min, n))
        for n in range(1, self.baseline_runs + 1):
            specs.append(self._spec(len(specs), f"baseline-run{n:02d}", "random", None, None, n))
        return specs

    def _spec(
        self,
        index: int,
        run_id: str,
        scheduler: Scheduler,
        k: float | None,
        o_min: float | None,
        n: int,
    ) -> RunSpec:
        return RunSpec(index, run_id, scheduler, k, o_min, n, self.first_seed + index)

    def to_dict(self) -> dict[str, Any]:
        """The plan as plain JSON values (``plan.json`` of a sweep folder)."""
        plain = asdict(self)
        plain["k_values"] = list(self.k_values)
        plain["o_min_values"] = list(self.o_min_values)
        return plain

    @staticmethod
    def from_dict(data: dict[str, Any]) -> SweepPlan:
        values = dict(data)
        values["k_values"] = tuple(float(k) for k in values["k_values"])
        values["o_min_values"] = tuple(float(o) for o in values["o_min_values"])
        return SweepPlan(**values)

    def differences(self, other: SweepPlan) -> list[str]:
        """What ``other`` changes in this plan, one ``name: old -> new`` per field."""
        mine, theirs = self.to_dict(), other.to_dict()
        return [
            f"{name}: {mine[name]} -> {theirs[name]}" for name in mine if mine[name] != theirs[name]
        ]
