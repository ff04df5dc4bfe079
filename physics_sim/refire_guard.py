"""Keeps the referee box from handling one machine event several times. No I/O; wall time is
passed in.

A real 2016-1 refbox (tag 2016-1) runs its CLIPS rules once per 40 ms timer cycle over every
message that arrived since the last cycle. Three of its rules, ``prod-pb-recv-SetMachineState``
and ``prod-pb-recv-MachineAddBase`` (production.clp) and ``order-recv-SetOrderDeliveredByColor``
(orders.clp), match the game-state fact besides the message and leave the message in place; only
a clean-up rule at the lowest salience removes it. Each SimTimeSync handled in the same cycle
moves the game time, which rewrites the game-state fact, and the rule fires again on the same
message. Measured against the real refbox (one MachineAddBase, syncs written in the same TCP
segment): alone, with one sync before or after it: added once; with two syncs: twice; with
three: three times. A base counted twice scores twice; a repeated "workpiece arrived" breaks the
station that just took it.

So a cycle that holds an event must hold at most one clock-moving sync. A cycle normally spans
40 ms, but on a loaded machine the refbox runs late, and one cycle then takes in everything that
arrived during the stall (seen: nine syncs and an event in one cycle, with syncs every 40 ms). No
message tells where the refbox's cycles fall, so the guard spaces what it sends by ``gap`` wall
seconds:

* two syncs go out at least ``gap`` apart (syncs that come sooner are left out; only the newest
  is kept: the refbox adds the difference between successive syncs to its game time, so leaving
  syncs out loses no game time, it only makes the refbox's clock step more coarsely);
* events go out without a sync, at least ``gap`` after the last sync and the last events, and the
  next sync at least ``gap`` after them; at most one event per station at a time: in a cycle the
  refbox's rules do not go in the order the messages came (seen: a delivery station's
  SetOrderDeliveredByColor handled after the AVAILABLE of the next workpiece, which had set the
  station's gate to the next order's, so the product scored "wrong delivery gate"). Events of
  different stations go together (one at a time, a gap apart, held events long enough to
  stall production in lockstep, where a wall second is nine game seconds).

Any two syncs are then ``gap`` apart, and the two syncs nearest an event ``2 * gap``: a cycle
delayed by less than ``2 * gap`` takes in an event with at most one sync. ``gap`` grows with the
refbox's stalls: it sends RobotInfo and MachineInfo every 0.25 s, so a longer silence of its
stream (:meth:`RefireGuard.heard`) is a stall; the gap is at least ``ADAPT`` times the longest
silence of the last ``SILENCE_WINDOW`` seconds (at most ``MAX_GAP``).

A referee box that acknowledges syncs (our emulator's extension) handles every sync at once and
has no cycles to share; the guard then lets everything through unchanged.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from google.protobuf.message import Message

from wireformat.msgs.llsf_msgs import OrderInfo_pb2, SimTimeSync_pb2

DEFAULT_GAP = 0.2
"""Wall seconds between two syncs, and on each side of an event batch (5 cycles of 40 ms); an
event's cycle may then run up to 0.4 s late."""

ADAPT = 0.75
SILENCE_WINDOW = 30.0
MAX_GAP = 1.0
NORMAL_SILENCE = 0.25  # the refbox's RobotInfo/MachineInfo period: no stall up to this


def station(event: Message) -> str:
    """The station an event is about: its machine, a delivery report its team's DS."""
    if isinstance(event, OrderInfo_pb2.SetOrderDeliveredByColor):
        return "C-DS" if event.team_color == 0 else "M-DS"
    return str(getattr(event, "machine_name", ""))


@dataclass(slots=True)
class RefireGuardStats:
    events: int = 0  # events sent
    syncs_sent: int = 0
    syncs_left_out: int = 0  # superseded by a newer sync within a gap
    held: float = 0.0  # wall seconds events waited, in total
    longest_silence: float = 0.0  # the refbox's longest silence seen (wall s)
    widest_gap: float = 0.0  # the widest gap the guard used (wall s)


@dataclass(slots=True)
class RefireGuard:
    """Orders the simulator's messages to the referee box; see the module docstring."""

    gap: float = DEFAULT_GAP
    stats: RefireGuardStats = field(default_factory=RefireGuardStats)
    _sync: Message | None = None  # the newest sync not sent yet
    _events: list[tuple[Message, float]] = field(default_factory=list)  # (event, came at)
    _last_sync: float = -math.inf  # wall time of the last sync sent
    _last_events: float = -math.inf  # wall time of the last event batch sent
    _heard: float | None = None  # when the refbox's stream last said something
    _silences: deque[tuple[float, float]] = field(default_factory=deque)  # (at, silence)

    def __post_init__(self) -> None:
        if not self.gap >= 0:
            raise ValueError(f"the gap must be >= 0 s, got {self.gap}")

    @property
    def current_gap(self) -> float:
        """The gap in use: the configured one, widened by the refbox's recent stalls."""
        if self.gap == 0:
            return 0.0
        longest = max((s for _, s in self._silences), default=0.0)
        return max(self.gap, min(MAX_GAP, ADAPT * longest))

    def heard(self, now: float) -> None:
        """The referee box's stream delivered a message at wall time ``now``."""
        if self._heard is not None:
            silence = now - self._heard
            if silence > NORMAL_SILENCE:
                self._silences.append((now, silence))
                self.stats.longest_silence = max(self.stats.longest_silence, silence)
        self._heard = now
        while self._silences and self._silences[0][0] < now - SILENCE_WINDOW:
            self._silences.popleft()

    def push(self, messages: list[Message], now: float) -> None:
        """Messages the world wants to send, in order: syncs and events."""
        for message in messages:
            if isinstance(message, SimTimeSync_pb2.SimTimeSync):
                self.stats.syncs_left_out += self._sync is not None
                self._sync = message
            else:
                self._events.append((message, now))

    def release(self, now: float) -> list[Message]:
        """What may go out at wall time ``now``, in order."""
        if self._events:
            if now < self._events_due:
                return []
            out: list[Message] = []
            stations: set[str] = set()
            while self._events and station(self._events[0][0]) not in stations:
                event, since = self._events.pop(0)
                stations.add(station(event))
                out.append(event)
                self.stats.events += 1
                self.stats.held += now - since
            self._last_events = now
            return out
        if self._sync is None or now < self._due:
            return []
        out = [self._sync]
        self._sync = None
        self.stats.syncs_sent += 1
        self._last_sync = now
        return out

    def _gap_now(self) -> float:
        gap = self.current_gap
        self.stats.widest_gap = max(self.stats.widest_gap, gap)
        return gap

    @property
    def _events_due(self) -> float:
        """When the next events may go: a gap after the last sync and after the last events."""
        return max(self._last_sync, self._last_events) + self._gap_now()

    @property
    def _due(self) -> float:
        """When the next sync may go."""
        return max(self._last_sync, self._last_events) + self._gap_now()

    @property
    def release_at(self) -> float | None:
        """The wall time at which something waiting may go out (None: nothing waits)."""
        if self._events:
            return self._events_due
        if self._sync is not None:
            return self._due
        return None

    def flush(self) -> list[Message]:
        """Everything waiting, in order, whatever the gap (the link is closing, or the referee
        box turned out to acknowledge syncs). A silence across it is no stall."""
        out = [m for m, _ in self._events] + ([self._sync] if self._sync is not None else [])
        self._sync, self._events, self._heard = None, [], None
        return out
