"""What one run of a sweep left: its status and the criteria of the team under test (cyan)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

from match_runner.sweep.plan import RunSpec

Status = Literal["ok", "failed", "interrupted"]
#: the criteria of section 7.1.2 as ``summary.json`` names them, in the CSV's order
CRITERIA = ("Zr", "Zw", "Lr", "Lw", "Pz", "Pl", "P", "Rz", "Rl", "acc_Z", "acc_L")
EXTRA = ("refbox_points", "all_reported_at")


@dataclass(frozen=True)
class RunResult:
    """``ok``: the game was played to its end; ``failed``: the match could not be played
    (retried on the next resume); ``interrupted``: the sweep was stopped (not recorded)."""

    spec: RunSpec
    status: Status
    error: str | None = None
    wall_seconds: float | None = None
    criteria: dict[str, Any] = field(default_factory=dict)
    run_dir: str = ""
    attempts: int = 1

    def with_attempts(self, attempts: int) -> RunResult:
        return replace(self, attempts=attempts)

    def line(self) -> str:
        """One line for the progress display."""
        head = f"{self.spec.label()}: "
        if self.status != "ok":
            reason = (self.error or self.status).splitlines()[0][:80]
            return head + f"{self.status} ({reason})"
        c = self.criteria
        acc = c.get("acc_Z")
        acc_text = "-" if acc is None else f"{acc:.2f}"
        return (
            head
            + f"P={c.get('P')} Pz={c.get('Pz')} Rz={c.get('Rz')} acc_Z={acc_text}"
            + (f" in {self.wall_seconds:.0f} s" if self.wall_seconds is not None else "")
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> RunResult:
        values = dict(data)
        values["spec"] = RunSpec(**values["spec"])
        return RunResult(**values)
