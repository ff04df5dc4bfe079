"""The real 2016-1 refbox's rule cycles, for the emulator's ``real-2016-1`` behaviour. No I/O.

The real referee box does not handle a message when it arrives: the network threads assert it
as a fact, and the CLIPS rules run over everything asserted once per 40 ms timer cycle (wall
time). Two things a team sees follow from that:

* a message waits for the next cycle, and every message of one cycle sees the same wall time;
* the re-fire quirk. ``prod-pb-recv-SetMachineState``, ``prod-pb-recv-MachineAddBase``
  (production.clp) and ``order-recv-SetOrderDeliveredByColor`` (orders.clp) match the
  game-state fact besides the message and do not retract the message (a clean-up rule at
  salience -4000 does, at the end of the cycle). Every SimTimeSync of the same cycle that moves
  the clock rewrites the game state (``game-update-gametime-points``, salience 5000), and the
  rule fires once more on the same message. Measured against the real refbox with one
  MachineAddBase and syncs in the same TCP segment, in either order: no sync or one sync, one
  base added; two syncs, two; three syncs, three.

So a cycle with k >= 1 clock-moving syncs handles each of those three messages k times and
every other message once (syncs that do not move the clock count as none). The three rules have
one salience, and CLIPS fires the newest activation first: of two such messages in one cycle the
later is handled first (seen on the real refbox: a delivery station's SetOrderDeliveredByColor
handled after the AVAILABLE of the next workpiece, which had set the station's gate to the next
order's: "wrong delivery gate"). :func:`cycle_steps`
lays a cycle out in that order: each sync, and after the first one everything else, after each
further one the re-firing messages again.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, TypeVar

from google.protobuf.message import Message

from wireformat.msgs.llsf_msgs import MachineCommands_pb2, OrderInfo_pb2, SimTimeSync_pb2
from wireformat.timestamps import seconds

REFIRING: tuple[type[Message], ...] = (
    MachineCommands_pb2.SetMachineState,
    MachineCommands_pb2.MachineAddBase,
    OrderInfo_pb2.SetOrderDeliveredByColor,
)
"""The messages whose rule fires again for each sync of its cycle."""

CYCLE_PERIOD = 0.04
"""Wall seconds between two rule cycles (``llsfrb/clips/timer-interval`` 40)."""

Origin = TypeVar("Origin")  # where a message came from (the shell's origin type)


def sync_time(sync: SimTimeSync_pb2.SimTimeSync) -> float:
    return seconds(sync.sim_time)


@dataclass(slots=True)
class CycleInbox(Generic[Origin]):
    """Messages received since the last cycle, in arrival order."""

    _pending: list[tuple[Message, Origin]] = field(default_factory=list)
    _last_sync: float | None = None  # the simulator time of the last sync handled
    refired: int = 0  # handlings beyond the first, in total (the quirk at work)

    def add(self, message: Message, origin: Origin) -> None:
        self._pending.append((message, origin))

    def __len__(self) -> int:
        return len(self._pending)

    def take(self) -> list[tuple[Message, Origin]]:
        """This cycle's handlings in order (see :func:`cycle_steps`); empties the inbox."""
        pending, self._pending = self._pending, []
        steps, self._last_sync = cycle_steps(pending, self._last_sync)
        self.refired += len(steps) - len(pending)
        return steps


def cycle_steps(
    pending: list[tuple[Message, Origin]], last_sync: float | None
) -> tuple[list[tuple[Message, Origin]], float | None]:
    """The order one cycle handles ``pending`` in, re-fires included, and the simulator time of
    its last sync. A sync moves the clock if its time differs from the one before (backwards
    too: the refbox follows it); the first one ever only sets the base, as in the refbox. One
    that does not move the clock does not rewrite the game state and so re-fires nothing."""
    is_sync = [isinstance(m, SimTimeSync_pb2.SimTimeSync) for m, _ in pending]
    others = [item for item, sync in zip(pending, is_sync, strict=True) if not sync]
    # the three rules share a salience, and CLIPS fires the newest activation first: a later
    # message of a cycle (with what its rule sets off) goes before an earlier one
    refiring = [(m, o) for m, o in reversed(others) if isinstance(m, REFIRING)]
    others = [(m, o) for m, o in others if not isinstance(m, REFIRING)] + refiring
    steps: list[tuple[Message, Origin]] = []
    moved = 0
    for item, sync in zip(pending, is_sync, strict=True):
        if not sync:
            continue
        steps.append(item)
        t = sync_time(item[0])  # type: ignore[arg-type]
        if last_sync is not None and t != last_sync:
            moved += 1
            steps += others if moved == 1 else refiring
        last_sync = t
    if moved == 0:
        steps += others
    return steps, last_sync
