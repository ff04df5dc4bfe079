"""The random baseline of section 7.1.1: random zones, maximum-vote reports, mirrored results.

"This scheduler distributes the zones to explore in a random fashion ... If a machine is found
in this zone, the robot tries to detect the light pattern. The zone of the machine is then
derived from the accumulated observations (i.e. maximum votes) and reported. If a machine of the
opponent team is detected, the result is mirrored and reported."

Decisions: the zone is drawn among the team's unexplored zones, then among the explored ones not
yet reported. A machine becomes reportable once it was seen during a finished task; its zone is
the zone with the most votes (the machine's own plus its counterpart's mirrored, ties: lower zone
number), its type the most seen pattern at the pair wherever it was seen. No decay, no O_min.
"""

from __future__ import annotations

import random

from field_model import counterpart
from teamserver.knowledge import KnowledgeBase, MachineSighting, ZoneState
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.schedulers.exploration import (
    SEARCHED,
    ExplorationReports,
    ZoneListWait,
    candidate_zones,
    explore_decision,
)
from teamserver.tasks import TaskKind, TaskResult


class RandomBaselineScheduler:
    name = "random"
    kinds = frozenset({TaskKind.EXPLORE})  # what it hands out (teamserver.dispatch)

    def __init__(self, kb: KnowledgeBase, rng: random.Random | None = None) -> None:
        self.kb = kb
        self.rng = rng or random.Random(0)
        self.proposed_reports = ExplorationReports(kb)
        self._found: set[str] = set()  # machine pairs seen during a finished task
        self.zone_list_wait = ZoneListWait()

    def next_task(self, robot: int, now: float) -> Decision | None:
        if self.zone_list_wait.waiting(self.kb, now):
            return None
        zones = candidate_zones(self.kb)
        for wanted in ((ZoneState.UNEXPLORED,), (ZoneState.EXPLORED, ZoneState.LIGHT_FOUND)):
            free = [z for z in zones if self.kb.zones[z].state in wanted]
            if free:
                zone = self.rng.choice(free)
                self.kb.schedule(zone)
                return explore_decision(self.kb, zone, "random zone")
        return None

    def task_done(self, decision: Decision, result: TaskResult, now: float) -> None:
        zone = decision.spec.zone
        if zone is None:
            return
        self.kb.unschedule(zone, searched=result.success or result.reason in SEARCHED)
        for sighting in self.kb.zones[zone].observations:
            if isinstance(sighting, MachineSighting):
                self._found.add(sighting.machine[2:])

    def task_returned(self, decision: Decision, now: float) -> Decision | None:
        return decision

    def max_vote_zone(self, machine: str) -> int | None:
        votes = self.kb.merged_counts().get(machine, {})
        if not votes:
            return None
        best = max(votes.values())
        return min(z for z, n in votes.items() if n == best)

    def reports(self, now: float) -> list[ReportEntry]:
        entries: list[ReportEntry] = []
        for machine in self.proposed_reports.own_machines():
            if machine[2:] not in self._found:
                continue
            zone = self.max_vote_zone(machine)
            mirrored = zone is not None and self.kb.zones[zone].counts.get(machine, 0.0) == 0.0
            type_string = self.kb.type_of(machine, anywhere=True)
            reason = "maximum votes" + (
                f" (mirrored from {counterpart(machine)})" if mirrored else ""
            )
            entry = self.proposed_reports.propose(machine, zone, type_string, reason)
            if entry is not None:
                entries.append(entry)
        return entries
