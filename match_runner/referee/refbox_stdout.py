"""What a real referee box's console says about a game, tallied per team. No I/O.

The real 2016-1 refbox prints every score it gives (``order-print-points`` in orders.clp)::

    07:51:18.072187 C: Awarding 3 points to team CYAN: Correct partial exploration report for
    C-DS: zone = Z4 (EXPLORATION @ 25.65)

(one line), and its production troubles as plain lines: ``Machine C-CS1 broken: <reason>``,
``Delivered item for order 3 (too many)``, ``Add base to machine C-RS1``. :func:`tally` reads
those into a :class:`RefboxTally`, the referee's own account of a match, to compare with what
``rcll match`` observed over the network (benchmarks/bench_real_refbox.py). Machine names start
with the team's letter (``C-``/``M-``), which is how a breakage is given to a team.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

_AWARD = re.compile(
    r"Awarding (?P<points>-?\d+) points to team (?P<team>[A-Z]+): (?P<reason>.*) "
    r"\((?P<phase>[A-Z_]+) @ (?P<time>[-\d.e]+)\)\s*$"
)
_MACHINE_MESSAGE = re.compile(
    r"(?P<message>Add base to machine (?P<machine>\S+)|Received state \S+ for machine (?P<of>\S+))"
)
_CLOCK = re.compile(r"^(?P<h>\d\d):(?P<m>\d\d):(?P<s>\d\d(?:\.\d+)?) ")
_BROKEN = re.compile(r"Machine (?P<machine>[CM]-[A-Z]+\d?) broken: (?P<reason>.*)$")
_EXPLORED = re.compile(
    r"^(?P<verdict>Correct|Wrong) partial exploration report for .*: (?P<what>zone|type) ="
)
TEAM_OF_LETTER = {"C": "CYAN", "M": "MAGENTA"}
REFIRE_WINDOW = 0.1
"""Wall seconds: the same "Add base" or "Received state" line of one machine twice within
this came from one message (the refbox's rule cycle is 40 ms; a robot takes seconds between two
bases)."""


@dataclass(slots=True)
class TeamTally:
    points: int = 0
    by_phase: dict[str, int] = field(default_factory=dict)
    verdicts: dict[str, int] = field(
        default_factory=lambda: {"Zr": 0, "Zw": 0, "Lr": 0, "Lw": 0}
    )  # exploration reports judged: zone right/wrong, type (light) right/wrong
    deliveries: int = 0  # products that counted for their order (in time, grace, too late)
    wrong_gate: int = 0  # delivered to the wrong gate (1 point, the order not served)
    too_many: int = 0  # deliveries beyond an order's quantity (a repeated delivery shows so)
    additional_bases: int = 0  # "Added additional base to ..." awards
    repeated: int = 0  # "Add base to machine" or "Received state" again in one cycle: a re-fire
    broken: list[str] = field(default_factory=list)  # "C-CS1: <reason>"
    broken_by_repeat: int = 0  # of those, within REFIRE_WINDOW after a repeated message


@dataclass(slots=True)
class RefboxTally:
    teams: dict[str, TeamTally] = field(default_factory=dict)

    def team(self, name: str) -> TeamTally:
        return self.teams.setdefault(name, TeamTally())


def tally(lines: Iterable[str]) -> RefboxTally:
    """Every award and breakage in a refbox console output, per team (``CYAN``/``MAGENTA``)."""
    result = RefboxTally()
    last: dict[str, float] = {}  # machine message -> when it was printed last
    repeated_at: dict[str, float] = {}  # machine -> when a message of it was printed again
    clock = 0.0  # the console time of the latest timed line
    for line in lines:
        if (stamp := _CLOCK.match(line)) is not None:
            clock = int(stamp["h"]) * 3600 + int(stamp["m"]) * 60 + float(stamp["s"])
        if (said := _MACHINE_MESSAGE.search(line)) is not None:
            machine, message = said["machine"] or said["of"], said["message"]
            if message in last and abs(clock - last[message]) < REFIRE_WINDOW:
                result.team(TEAM_OF_LETTER.get(machine[0], "?")).repeated += 1
                repeated_at[machine] = clock
            last[message] = clock
        elif (award := _AWARD.search(line)) is not None:
            team = result.team(award["team"])
            points, reason, phase = int(award["points"]), award["reason"], award["phase"]
            team.points += points
            team.by_phase[phase] = team.by_phase.get(phase, 0) + points
            if (explored := _EXPLORED.match(reason)) is not None:
                letter = "Z" if explored["what"] == "zone" else "L"
                team.verdicts[letter + ("r" if explored["verdict"] == "Correct" else "w")] += 1
            elif reason.startswith("Delivered item for order"):
                if reason.endswith("(too many)"):
                    team.too_many += 1
                elif reason.endswith("(wrong delivery gate)"):
                    team.wrong_gate += 1
                elif not reason.endswith("(too soon, before time window)"):
                    team.deliveries += 1  # in time, in the grace time or too late
            elif reason.startswith("Added additional base"):
                team.additional_bases += 1
        elif (broken := _BROKEN.search(line)) is not None:
            machine = broken["machine"]
            team = result.team(TEAM_OF_LETTER[machine[0]])
            team.broken.append(f"{machine}: {broken['reason'].strip()}")
            if machine in repeated_at and clock - repeated_at[machine] < REFIRE_WINDOW:
                team.broken_by_repeat += 1
    return result
