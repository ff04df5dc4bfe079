"""The exploration scheduler of section 6.5.2 (Algorithm 4) with its parameters k and O_min.

Next zone, as in Algorithm 4: the queue is (swapped zones not yet explored, unexplored zones,
explored zones, zones with a light found), each part sorted by the conflict-free count of the
machine placed there, highest first (ties: lower zone number); zones whose count is zero are
dropped, except the swapped zones (the "special heuristic": ExplorationInfo advertises them as
the team's, so they hold a machine of the team). An empty queue falls back to a random zone.

Decisions of this implementation where the thesis is silent (docs/teamserver.md):

* Only zones the ExplorationInfo lists for the team are explored (they hold all its machines);
  tasks wait up to 3 s of game time for the first ExplorationInfo, then, without one, every zone
  is a candidate.
* Scheduled and reported zones are never handed out again; the random fallback draws among the
  unexplored zones, then among the explored ones; when nothing is left, or every machine of the
  team has both fields reported, the robot gets no task.
* Reports: a machine's zone goes out once its conflict-free count reaches O_min (and is above
  zero, so O_min = 0 still needs one observation); its type string once the light pattern seen in
  that zone pairs with an ExplorationInfo signal. Each field is proposed once; a zone becomes
  REPORTED when both fields of its machine are out.
"""

from __future__ import annotations

import random

from field_model import machine_team
from teamserver.knowledge import KnowledgeBase, ZoneState
from teamserver.schedulers.base import Decision, ReportEntry
from teamserver.tasks import FailureReason, TaskKind, TaskResult, TaskSpec

#: Failure reasons after which the zone counts as searched.
SEARCHED = frozenset({FailureReason.MACHINE_NOT_FOUND, FailureReason.LIGHT_NOT_DETECTED})


class ExplorationReports:
    """Which report fields were proposed; shared by both exploration schedulers."""

    def __init__(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        self.zone_sent: dict[str, int] = {}
        self.type_sent: dict[str, str] = {}

    def own_machines(self) -> list[str]:
        return [m for m in self.kb.machines if machine_team(m) is self.kb.team]

    def restore(self, machine: str, zone: int | None, type_string: str | None) -> None:
        """A report sent before a restart."""
        if zone is not None:
            self.zone_sent[machine] = zone
        if type_string is not None:
            self.type_sent[machine] = type_string
        self._mark(machine)

    def propose(
        self, machine: str, zone: int | None, type_string: str | None, reason: str
    ) -> ReportEntry | None:
        if machine in self.zone_sent:
            zone = None
        if machine in self.type_sent:
            type_string = None
        if zone is None and type_string is None:
            return None
        if zone is not None:
            self.zone_sent[machine] = zone
        if type_string is not None:
            self.type_sent[machine] = type_string
        self._mark(machine)
        return ReportEntry(machine, zone, type_string, reason)

    def _mark(self, machine: str) -> None:
        zone = self.zone_sent.get(machine)
        if zone is not None and machine in self.type_sent:
            self.kb.mark_reported(zone)


REST = 5.0  # game seconds a zone rests per exploration failed in a row
MAX_REST = 30.0


def explore_decision(kb: KnowledgeBase, zone: int, reason: str) -> Decision:
    guess = kb.machine_in(zone) or ""
    spec = TaskSpec(TaskKind.EXPLORE, machine=guess, zone=zone)
    return Decision(spec, reason, key=f"Z{zone}")


def candidate_zones(kb: KnowledgeBase) -> list[int]:
    own = kb.own_zones
    return sorted(own) if own else list(kb.layout.zones)


class ZoneListWait:
    """Hold exploration tasks back until ExplorationInfo named the team's zones, for at most
    ``grace`` game seconds after the first request (the referee box sends it once a second)."""

    def __init__(self, grace: float = 3.0) -> None:
        self.grace = grace
        self._first: float | None = None

    def waiting(self, kb: KnowledgeBase, now: float) -> bool:
        if kb.own_zones is not None:
            return False
        if self._first is None:
            self._first = now
        return now - self._first < self.grace


class ExplorationScheduler:
    """Algorithm 4 over the knowledge base; k lives in the knowledge base (its decay)."""

    name = "exploration"
    kinds = frozenset({TaskKind.EXPLORE})  # what it hands out (teamserver.dispatch)

    def __init__(self, kb: KnowledgeBase, o_min: float = 25.0, rng: random.Random | None = None):
        if o_min < 0:
            raise ValueError(f"O_min must be >= 0, got {o_min}")
        self.kb = kb
        self.o_min = o_min
        self.rng = rng or random.Random(0)
        self.proposed_reports = ExplorationReports(kb)
        self.zone_list_wait = ZoneListWait()
        self.failures: dict[int, int] = {}  # zone -> explorations failed in a row (unsearched)
        self.resting: dict[int, float] = {}  # zone -> game time before which it is not handed out

    def queue(self) -> list[int]:
        """Algorithm 4's zone queue, before the random fallback."""
        kb = self.kb
        zones = candidate_zones(kb)
        state = {z: kb.zones[z].state for z in zones}
        count = {z: kb.count_in(z) for z in zones}
        mirr = [z for z in kb.swapped_zones() if state.get(z) is ZoneState.UNEXPLORED]

        def by_count(wanted: ZoneState) -> list[int]:
            chosen = [z for z in zones if state[z] is wanted and z not in mirr and count[z] > 0]
            return sorted(chosen, key=lambda z: (-count[z], z))

        return (
            mirr
            + by_count(ZoneState.UNEXPLORED)
            + by_count(ZoneState.EXPLORED)
            + by_count(ZoneState.LIGHT_FOUND)
        )

    def done(self) -> bool:
        """Every machine of the team has its zone and type reported."""
        own = self.proposed_reports.own_machines()
        return all(
            m in self.proposed_reports.zone_sent and m in self.proposed_reports.type_sent
            for m in own
        )

    def next_task(self, robot: int, now: float) -> Decision | None:
        if self.done() or self.zone_list_wait.waiting(self.kb, now):
            return None  # nothing left that could score, or the team's zones not known yet
        queue = [z for z in self.queue() if self.resting.get(z, -1.0) <= now]
        if queue:
            zone, reason = queue[0], f"Algorithm 4 queue head (count {self.kb.count_in(queue[0])})"
            if zone in self.kb.swapped_zones():
                reason = "swapped zone not yet explored"
        else:
            picked = self._random_zone(now)
            if picked is None:
                return None
            zone, reason = picked, "random zone (queue empty)"
        self.kb.schedule(zone)
        return explore_decision(self.kb, zone, reason)

    def _random_zone(self, now: float) -> int | None:
        zones = [z for z in candidate_zones(self.kb) if self.resting.get(z, -1.0) <= now]
        for wanted in ((ZoneState.UNEXPLORED,), (ZoneState.EXPLORED, ZoneState.LIGHT_FOUND)):
            free = [z for z in zones if self.kb.zones[z].state in wanted]
            if free:
                return self.rng.choice(free)
        return None

    def task_done(self, decision: Decision, result: TaskResult, now: float) -> None:
        zone = decision.spec.zone
        if zone is not None:
            searched = result.success or result.reason in SEARCHED
            self.kb.unschedule(zone, searched=searched)
            # a zone whose exploration keeps failing unsearched (its machine out of the robots'
            # reach) rests a while, longer each time: no loop of instantly failing tasks
            self.failures[zone] = 0 if searched else self.failures.get(zone, 0) + 1
            if not searched:
                self.resting[zone] = now + min(REST * self.failures[zone], MAX_REST)

    def task_returned(self, decision: Decision, now: float) -> Decision | None:
        return decision  # the zone stays SCHEDULED for the next robot

    def reports(self, now: float) -> list[ReportEntry]:
        entries: list[ReportEntry] = []
        placed = self.kb.conflict_free()
        for machine in self.proposed_reports.own_machines():
            p = placed.get(machine)
            if p is None:
                continue
            zone = p.zone if p.count > 0 and p.count >= self.o_min else None
            type_string = self.kb.type_of(machine)
            reason = f"count {p.count:g} >= O_min {self.o_min:g}" if zone else "light seen"
            entry = self.proposed_reports.propose(machine, zone, type_string, reason)
            if entry is not None:
                entries.append(entry)
        return entries
