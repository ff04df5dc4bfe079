"""The evaluation criteria of the thesis's section 7.1.2 (equations 7.1-7.7), per team, from the
referee box's game report.

The referee box scores the first zone and the first type reported for each of a team's own
machines (``Correct zone reported for C-BS``, ``Wrong type reported for ...``): those point events
are the reports the criteria count. Decisions where the thesis is silent:

* P_z, P_l and P are the equations' values, unclamped; the referee box's exploration total
  (floored at 0 by the rules) is given beside them as ``refbox_points``.
* acc_Z and acc_L are None when nothing of that kind was reported (R = 0).
* "All machines reported" means zone and type of each of the team's six machines scored,
  right or wrong; ``all_reported_at`` is the exploration game time of the last of those twelve
  events, None if the team never got there.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from typing import Any

MACHINES_PER_TEAM = 6
_REPORT = re.compile(r"^(Correct|Wrong) (zone|type) reported for (\S+)$")


@dataclass(frozen=True)
class ExplorationCriteria:
    """Z_r, Z_w, L_r, L_w and what the thesis derives from them, for one team."""

    zr: int
    zw: int
    lr: int
    lw: int
    refbox_points: int
    all_reported_at: float | None

    @property
    def pz(self) -> int:  # (7.1)
        return 3 * self.zr - 2 * self.zw

    @property
    def pl(self) -> int:  # (7.2)
        return 5 * self.lr - 4 * self.lw

    @property
    def p(self) -> int:  # (7.3)
        return self.pz + self.pl

    @property
    def rz(self) -> int:  # (7.4)
        return self.zr + self.zw

    @property
    def rl(self) -> int:  # (7.5)
        return self.lr + self.lw

    @property
    def acc_z(self) -> float | None:  # (7.6)
        return self.zr / self.rz if self.rz else None

    @property
    def acc_l(self) -> float | None:  # (7.7)
        return self.lr / self.rl if self.rl else None

    def to_dict(self) -> dict[str, Any]:
        """The criteria under the thesis's names (Zr ... acc_L)."""
        plain = asdict(self)
        return {
            "Zr": self.zr,
            "Zw": self.zw,
            "Lr": self.lr,
            "Lw": self.lw,
            "Pz": self.pz,
            "Pl": self.pl,
            "P": self.p,
            "Rz": self.rz,
            "Rl": self.rl,
            "acc_Z": self.acc_z,
            "acc_L": self.acc_l,
            "refbox_points": plain["refbox_points"],
            "all_reported_at": plain["all_reported_at"],
        }


def exploration_criteria(report: dict[str, Any], team: str) -> ExplorationCriteria:
    """The criteria of ``team`` (CYAN or MAGENTA) from a game report's point events."""
    counts = {("Correct", "zone"): 0, ("Wrong", "zone"): 0, ("Correct", "type"): 0}
    counts[("Wrong", "type")] = 0
    fields: set[tuple[str, str]] = set()
    all_at: float | None = None
    points = 0
    for event in report.get("point_events", []):
        if event.get("team") != team or event.get("phase") != "EXPLORATION":
            continue
        points += int(event.get("points", 0))
        match = _REPORT.match(str(event.get("reason", "")))
        if match is None:
            continue
        verdict, kind, machine = match.groups()
        counts[(verdict, kind)] += 1
        fields.add((machine, kind))
        if all_at is None and len(fields) == 2 * MACHINES_PER_TEAM:
            all_at = float(event["game_time"])
    refbox = report.get("phase_totals", {}).get(team, {}).get("EXPLORATION", max(points, 0))
    return ExplorationCriteria(
        zr=counts[("Correct", "zone")],
        zw=counts[("Wrong", "zone")],
        lr=counts[("Correct", "type")],
        lw=counts[("Wrong", "type")],
        refbox_points=int(refbox),
        all_reported_at=all_at,
    )
