"""The knowledge base of section 6.5.2.1: the zone matrix, observations, the team's field.

I/O-free and clock-free: it is fed observations (with their game time) and answers questions.

* Zone matrix: each :class:`ZoneCell` holds its number, physical neighbours, mirrored zone,
  centre, exploration state and its observations.
* Counts: every machine observation adds 1 to (zone, machine); a search that finds a zone empty
  multiplies the counts of that zone by (1 - k), the thesis's decay factor k (the reading that
  makes a higher k penalise more, thesis-notes section 1.1).
* Algorithm 2 (:meth:`KnowledgeBase.merged_counts`): every observation also counts, mirrored, for
  the counterpart machine (integrity 3.25: C-X in z  <=>  M-X in mirrored(z)).
* Algorithm 3 (:meth:`KnowledgeBase.conflict_free`): one zone per machine *and* one machine per
  zone (3.24, which the thesis's algorithm does not enforce), greedily by merged count. Ties are
  broken deterministically: higher count first, then the machine pair's name (BS < CS1 < CS2 < DS
  < RS1 < RS2), then the lower zone number. A pair placed in z also takes mirrored(z). When the
  referee box's ExplorationInfo has named the team's zones, a team's machines are only placed in
  that team's zones (team-visible information, not ground truth).
* Share (:meth:`KnowledgeBase.share`): the part of a machine's merged count that lies in one
  zone, what TeamFieldBelief sends as its probability (1 for a zone made certain by the team
  MachineInfo at production start). The Bayesian belief of section 3.4 (eq. 3.29) is not kept:
  nothing decided on it; issue 26 (an uncertain world) brings it back where a decision needs it.
"""

from __future__ import annotations

import enum
import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from field_model import MACHINE_NAMES, Pose2D, Team, counterpart, machine_team, mirror_pose
from teamserver.field import RCLL2016_LAYOUT, FieldLayout
from teamserver.lights import LampPattern, type_of_pattern


class ZoneState(enum.StrEnum):
    """Exploration state of a zone (section 6.5.2)."""

    UNEXPLORED = "UNEXPLORED"  # no robot has been at this zone
    EXPLORED = "EXPLORED"  # visited, no light found
    LIGHT_FOUND = "LIGHT_FOUND"  # a light was seen, not yet reported
    REPORTED = "REPORTED"  # the machine in it was reported
    SCHEDULED = "SCHEDULED"  # a robot tries to explore it


@dataclass(frozen=True, slots=True)
class MachineSighting:
    """Robot ``robot`` saw ``machine`` in ``zone`` (table 6.10)."""

    robot: int
    zone: int
    machine: str
    confidence: float = 1.0
    game_time: float = 0.0
    pose: tuple[float, float, float] | None = None  # measured machine pose (x, y, yaw)


@dataclass(frozen=True, slots=True)
class LightSighting:
    """Robot ``robot`` saw ``machine`` in ``zone`` show ``pattern`` (table 6.11)."""

    robot: int
    zone: int
    machine: str
    pattern: LampPattern
    confidence: float = 1.0
    game_time: float = 0.0


@dataclass(frozen=True, slots=True)
class EmptyZoneSighting:
    """Robot ``robot`` searched ``zone`` and found no machine in it."""

    robot: int
    zone: int
    game_time: float = 0.0


Sighting = MachineSighting | LightSighting | EmptyZoneSighting


@dataclass
class ZoneCell:
    """One zone of the matrix."""

    number: int
    neighbours: tuple[int, ...]
    mirror: int
    centre: tuple[float, float]
    state: ZoneState = ZoneState.UNEXPLORED
    state_before: ZoneState = ZoneState.UNEXPLORED  # what SCHEDULED returns to
    observations: list[Sighting] = field(default_factory=list)
    counts: dict[str, float] = field(default_factory=dict)  # machine -> (decayed) count


@dataclass(frozen=True, slots=True)
class Placement:
    """Where the conflict-free field puts a machine, and the evidence behind it."""

    zone: int
    count: float
    certain: bool = False


def pair_of(machine: str) -> str:
    """The machine pair's name: ``C-RS1`` -> ``RS1``."""
    return machine[2:]


class KnowledgeBase:
    """The team's belief of the field; one per team and match."""

    def __init__(
        self,
        team: Team,
        layout: FieldLayout = RCLL2016_LAYOUT,
        decay: float = 0.5,
        machines: Iterable[str] = MACHINE_NAMES,
    ) -> None:
        if not 0.0 <= decay <= 1.0:
            raise ValueError(f"decay factor k must be in [0, 1], got {decay}")
        self.team = team
        self.layout = layout
        self.decay = decay
        self.machines = tuple(machines)
        self.pairs = tuple(sorted({pair_of(m) for m in self.machines}))
        self.zones = {
            z: ZoneCell(z, layout.neighbours[z], layout.mirror(z), layout.centres[z])
            for z in layout.zones
        }
        self.team_zones: dict[Team, frozenset[int]] = {}
        self.signals: dict[str, LampPattern] = {}
        self.certain: dict[str, int] = {}
        self._lights: dict[str, Counter[tuple[int, LampPattern]]] = defaultdict(Counter)
        self._mirror = {z: layout.mirror(z) for z in layout.zones}
        self._mate = {m: counterpart(m) for m in self.machines}
        self._merged: dict[str, dict[int, float]] = {m: {} for m in self.machines}
        # (machine, zone) -> sums of x, y, cos(yaw), sin(yaw) and their count
        self._poses: dict[tuple[str, int], list[float]] = {}
        self._version = 0
        self._cache: tuple[int, dict[str, Placement], dict[int, str]] | None = None

    # -- what the referee box told us ------------------------------------------------------
    def set_exploration_info(
        self, zones: Mapping[Team, Iterable[int]], signals: Mapping[str, LampPattern]
    ) -> None:
        """ExplorationInfo: each team's zone list (its machines stand there) and the signals."""
        self.team_zones = {team: frozenset(zs) for team, zs in zones.items() if zs}
        self.signals = dict(signals)
        self._version += 1

    @property
    def own_zones(self) -> frozenset[int] | None:
        return self.team_zones.get(self.team)

    def swapped_zones(self) -> list[int]:
        """Zones of the team's list that lie in the other half: where its swapped machines are."""
        own = self.own_zones or frozenset()
        return sorted(z for z in own if self.layout.team_of(z) is not self.team)

    def set_certain(self, machine: str, zone: int) -> None:
        """The referee box said where the machine is (team MachineInfo in production)."""
        self.certain[machine] = zone
        self.certain[counterpart(machine)] = self.layout.mirror(zone)
        self._version += 1

    # -- observations ----------------------------------------------------------------------
    def add(self, sighting: Sighting) -> None:
        """Take in one observation (unknown zones and machines are ignored)."""
        cell = self.zones.get(sighting.zone)
        if cell is None:
            return
        if isinstance(sighting, MachineSighting):
            if sighting.machine not in self._mate:
                return
            cell.counts[sighting.machine] = cell.counts.get(sighting.machine, 0.0) + 1.0
            self._merge(sighting.machine, sighting.zone, 1.0)
            if sighting.pose is not None:
                self._add_pose(sighting.machine, sighting.zone, sighting.pose)
        elif isinstance(sighting, LightSighting):
            if sighting.machine not in self._mate:
                return
            self._lights[pair_of(sighting.machine)][(sighting.zone, sighting.pattern)] += 1
            if cell.state is ZoneState.SCHEDULED:
                if cell.state_before is not ZoneState.REPORTED:
                    cell.state_before = ZoneState.LIGHT_FOUND
            elif cell.state is not ZoneState.REPORTED:
                cell.state = ZoneState.LIGHT_FOUND
        else:
            factor = 1.0 - self.decay
            for machine, old in cell.counts.items():
                cell.counts[machine] = old * factor
                self._merge(machine, sighting.zone, old * factor - old)
        cell.observations.append(sighting)
        self._version += 1

    def _add_pose(self, machine: str, zone: int, pose: tuple[float, float, float]) -> None:
        mirror = mirror_pose(Pose2D(*pose))  # the counterpart stands mirrored
        mirrored = (mirror.x, mirror.y, mirror.yaw)
        for m, z, (px, py, pyaw) in (
            (machine, zone, pose),
            (self._mate[machine], self._mirror[zone], mirrored),
        ):
            sums = self._poses.setdefault((m, z), [0.0, 0.0, 0.0, 0.0, 0.0])
            sums[0] += px
            sums[1] += py
            sums[2] += math.cos(pyaw)
            sums[3] += math.sin(pyaw)
            sums[4] += 1.0

    def pose_of(self, machine: str) -> tuple[float, float, float] | None:
        """The mean measured pose of the machine in the zone the conflict-free field puts it."""
        placed = self.conflict_free().get(machine)
        if placed is None:
            return None
        sums = self._poses.get((machine, placed.zone))
        if sums is None:
            return None
        n = sums[4]
        return sums[0] / n, sums[1] / n, math.atan2(sums[3], sums[2])

    @property
    def version(self) -> int:
        """Changes with every observation and referee-box fact."""
        return self._version

    # -- Algorithm 2 and 3 -----------------------------------------------------------------
    def _merge(self, machine: str, zone: int, delta: float) -> None:
        row = self._merged[machine]
        row[zone] = row.get(zone, 0.0) + delta
        mate_row, mirror = self._merged[self._mate[machine]], self._mirror[zone]
        mate_row[mirror] = mate_row.get(mirror, 0.0) + delta

    def merged_counts(self) -> dict[str, dict[int, float]]:
        """Algorithm 2: per machine, its counts plus its counterpart's counts mirrored (kept
        up to date on every observation; do not modify)."""
        return self._merged

    def _allowed(self, machine: str, zone: int) -> bool:
        zones = self.team_zones.get(machine_team(machine))
        return zones is None or zone in zones

    def conflict_free(self) -> dict[str, Placement]:
        """Algorithm 3: at most one zone per machine and one machine per zone, mirror-consistent
        (cached until the next observation)."""
        return self._placement()[0]

    def _placement(self) -> tuple[dict[str, Placement], dict[int, str]]:
        if self._cache is not None and self._cache[0] == self._version:
            return self._cache[1], self._cache[2]
        placed: dict[str, Placement] = {}
        used: set[int] = set()
        mirror = self.layout.mirror
        for machine in sorted(self.certain):
            zone = self.certain[machine]
            placed[machine] = Placement(zone, math.inf, certain=True)
            used.add(zone)
        merged = self._merged
        cyan = {pair_of(m): m for m in self.machines if machine_team(m) is Team.CYAN}
        candidates: list[tuple[float, str, int]] = []
        for pair, machine in cyan.items():
            if machine in placed:
                continue
            for zone, count in merged.get(machine, {}).items():
                if count > 0.0 and self._allowed(machine, zone):
                    candidates.append((-count, pair, zone))
        candidates.sort()
        for neg_count, pair, zone in candidates:
            machine = cyan[pair]
            mirror_zone = mirror(zone)
            if machine in placed or zone in used or mirror_zone in used:
                continue
            placed[machine] = Placement(zone, -neg_count)
            placed[counterpart(machine)] = Placement(mirror_zone, -neg_count)
            used.update((zone, mirror_zone))
        by_zone = {p.zone: machine for machine, p in placed.items()}
        self._cache = (self._version, placed, by_zone)
        return placed, by_zone

    def machine_in(self, zone: int) -> str | None:
        """The machine the conflict-free field places in ``zone``."""
        return self._placement()[1].get(zone)

    def count_in(self, zone: int) -> float:
        """The conflict-free count of the machine placed in ``zone`` (0 if none)."""
        placed, by_zone = self._placement()
        machine = by_zone.get(zone)
        return 0.0 if machine is None else placed[machine].count

    # -- how sure the field is -------------------------------------------------------------
    def share(self, machine: str, zone: int) -> float:
        """The part of the machine's merged count (Algorithm 2) that lies in ``zone``, in [0, 1];
        1 where the referee box said the machine is."""
        if machine in self.certain:
            return 1.0 if self.certain[machine] == zone else 0.0
        counts = self._merged.get(machine, {})
        total = sum(c for c in counts.values() if c > 0.0)
        return min(1.0, max(0.0, counts.get(zone, 0.0)) / total) if total > 0.0 else 0.0

    # -- light pattern -> type string ------------------------------------------------------
    def pattern_of(self, machine: str, anywhere: bool = False) -> LampPattern | None:
        """The pattern most often seen at the machine pair (a unique winner, else None). Only
        sightings made in the zone the conflict-free field puts the sighted machine in count
        (thesis L2695), unless ``anywhere``."""
        pair = pair_of(machine)
        here: set[int] | None = None
        if not anywhere:
            placed = self.conflict_free()
            here = {placed[m].zone for m in (machine, counterpart(machine)) if m in placed}
        votes: Counter[LampPattern] = Counter()
        for (zone, pattern), n in self._lights.get(pair, Counter()).items():
            if here is None or zone in here:
                votes[pattern] += n
        if not votes:
            return None
        best = max(votes.values())
        winners = [p for p, n in votes.items() if n == best]
        return winners[0] if len(winners) == 1 else None

    def type_of(self, machine: str, anywhere: bool = False) -> str | None:
        """The type string to report for the machine, once its light is known."""
        pattern = self.pattern_of(machine, anywhere)
        return None if pattern is None else type_of_pattern(self.signals, pattern)

    # -- zone states -----------------------------------------------------------------------
    def schedule(self, zone: int) -> None:
        cell = self.zones[zone]
        if cell.state is not ZoneState.SCHEDULED:
            cell.state_before, cell.state = cell.state, ZoneState.SCHEDULED

    def unschedule(self, zone: int, searched: bool) -> None:
        """A robot is done with the zone: it was searched (EXPLORED, unless a light or report
        says more), or the robot gave up (back to the state before)."""
        cell = self.zones[zone]
        if cell.state is not ZoneState.SCHEDULED:
            return
        before = cell.state_before
        if searched and before is ZoneState.UNEXPLORED:
            before = ZoneState.EXPLORED
        cell.state = before

    def mark_reported(self, zone: int) -> None:
        cell = self.zones[zone]
        if cell.state is ZoneState.SCHEDULED:
            cell.state_before = ZoneState.REPORTED
        else:
            cell.state = ZoneState.REPORTED

    def states(self) -> dict[int, ZoneState]:
        return {z: cell.state for z, cell in self.zones.items()}


def integrity_violations(
    placement: Mapping[str, Placement], layout: FieldLayout = RCLL2016_LAYOUT
) -> list[str]:
    """What breaks constraints 3.24 (one machine per zone and vice versa) and 3.25 (C-X in z
    iff M-X in mirrored(z)) in a placement."""
    problems: list[str] = []
    by_zone: dict[int, list[str]] = defaultdict(list)
    for machine, p in placement.items():
        by_zone[p.zone].append(machine)
    for zone, machines in sorted(by_zone.items()):
        if len(machines) > 1:
            problems.append(f"3.24: Z{zone} holds {', '.join(sorted(machines))}")
    for machine, p in sorted(placement.items()):
        mate = placement.get(counterpart(machine))
        if mate is None or mate.zone != layout.mirror(p.zone):
            problems.append(
                f"3.25: {machine} in Z{p.zone} but {counterpart(machine)} is not mirrored"
            )
    return problems
