"""Exploration reports (rules-2016.md section 4.3) and the ExplorationInfo zone list (4.2).

One record per machine name, owned by the first team that names it. The first reported type
and the first reported zone are each scored once, and only for the team the machine belongs
to: type +5/-4, zone +3/-2. Quirks kept: a report naming the other team's machine (or an
unknown name) creates a record under the reporter that scores nothing; the owner's later
report still scores, but the record stays listed for the first reporter.
"""

from __future__ import annotations

from dataclasses import dataclass

from field_model import MACHINE_NAMES, Team, machine_team, mirror_zone, zone_team
from refbox_emulator.placement import pair_of
from refbox_emulator.scoring import Award

TYPE_CORRECT, TYPE_WRONG = 5, -4
ZONE_CORRECT, ZONE_WRONG = 3, -2


@dataclass(frozen=True, slots=True)
class ReportEntry:
    """One entry of a MachineReport: a machine name with an optional type string and zone."""

    name: str
    type: str | None = None
    zone: int | None = None


@dataclass(slots=True)
class ExplorationRecord:
    """What is known about one machine name; verdicts are set when a field is scored."""

    name: str
    reporter: Team
    type_correct: bool | None = None
    zone_correct: bool | None = None

    @property
    def complete(self) -> bool:
        """Both the type and the zone have been scored."""
        return self.type_correct is not None and self.zone_correct is not None

    @property
    def correct(self) -> bool:
        """Both scored fields were correct."""
        return bool(self.type_correct and self.zone_correct)


@dataclass(slots=True)
class ReportOutcome:
    """What one MachineReport changed: awards, and machines whose record became complete
    (name -> whether both fields were correct)."""

    awards: list[Award]
    completed: dict[str, bool]


class ExplorationRecords:
    """All exploration records of a game."""

    def __init__(self, zones: dict[str, int], type_strings: dict[str, str]) -> None:
        self._zones = zones
        self._type_strings = type_strings
        self.records: dict[str, ExplorationRecord] = {}

    def report(self, team: Team, entries: list[ReportEntry]) -> ReportOutcome:
        """Apply one MachineReport of ``team``; entries in message order (the first entry for
        a name wins because it scores its fields before later ones are looked at)."""
        outcome = ReportOutcome([], {})
        for entry in entries:
            record = self.records.get(entry.name)
            if record is None:
                record = self.records[entry.name] = ExplorationRecord(entry.name, team)
            if entry.name not in MACHINE_NAMES or machine_team(entry.name) is not team:
                continue
            was_complete = record.complete
            if entry.type is not None and record.type_correct is None:
                record.type_correct = entry.type == self._type_strings[pair_of(entry.name)]
                outcome.awards.append(
                    Award(
                        team,
                        TYPE_CORRECT if record.type_correct else TYPE_WRONG,
                        f"{'Correct' if record.type_correct else 'Wrong'} type reported "
                        f"for {entry.name}",
                    )
                )
            if entry.zone is not None and record.zone_correct is None:
                record.zone_correct = entry.zone == self._zones[entry.name]
                outcome.awards.append(
                    Award(
                        team,
                        ZONE_CORRECT if record.zone_correct else ZONE_WRONG,
                        f"{'Correct' if record.zone_correct else 'Wrong'} zone reported "
                        f"for {entry.name}",
                    )
                )
            if record.complete and not was_complete:
                outcome.completed[entry.name] = record.correct
        return outcome

    def reported_by(self, team: Team) -> list[str]:
        """Names of all records owned by a team, in creation order (MachineReportInfo)."""
        return [r.name for r in self.records.values() if r.reporter is team]

    def verdicts(self, name: str) -> tuple[bool | None, bool | None]:
        """(type verdict, zone verdict) of a machine; None where not scored yet."""
        record = self.records.get(name)
        if record is None:
            return None, None
        return record.type_correct, record.zone_correct


def exploration_zones(zones: dict[str, int], team: Team) -> list[int]:
    """A team's 12 exploration zones (section 4.2): its own half in zone order, where each
    zone whose mirror holds one of the team's swapped machines is replaced by that mirror."""
    own_machines = {z for name, z in zones.items() if machine_team(name) is team}
    own_half = [z for z in range(1, 25) if zone_team(z) is team]
    return [mirror_zone(z) if mirror_zone(z) in own_machines else z for z in own_half]
