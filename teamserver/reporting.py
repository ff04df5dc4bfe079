"""Machine reports and prepares to the referee box, sent again until they are known to have taken.

UDP loses datagrams, so both books re-send (I/O-free: they return the messages due at ``now``).

* :class:`ReportBook`: each proposed entry is sent at once and again every ``period`` seconds until
  MachineReportInfo lists the machine and the entry went out ``repeats`` times (the referee box
  scores the first value of each field, so repeating an entry cannot change the score). Entries
  due together for one machine travel as one entry (a MachineReport naming a machine twice counts
  only the first).
  A machine MachineReportInfo listed and no longer lists was forgotten by the referee box (it
  restarted: a new game, no records): every entry sent for it goes out again, unchanged, until
  listed (``resent`` names those machines for the log). A clock that went back makes every
  pending entry due at once (a guard: the teamserver's match clock is monotonic).
* :class:`PrepareBook`: a PrepareMachine is re-sent until a team MachineInfo received after the
  first send shows the machine busy with it (PREPARED or later, or BROKEN), or the task it was for
  is over. It is re-sent only on evidence that it did not take: a MachineInfo received after the
  latest send still shows the machine IDLE (and ``period`` has passed). A blind re-send could
  prepare a machine again that took the first one and is back to IDLE before any MachineInfo
  showed it busy (a delivery station cycles at once in simulation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from field_model import MachineState, Team
from teamserver.machines import TAKEN_STATES, Prepare
from teamserver.referee_view import RefereeView
from teamserver.schedulers.base import ReportEntry
from wireformat.msgs.llsf_msgs import MachineInstructions_pb2, MachineReport_pb2


@dataclass
class _Report:
    entry: ReportEntry
    sends: int = 0
    last_sent: float = float("-inf")


class ReportBook:
    def __init__(self, team: Team, period: float = 1.0, repeats: int = 3) -> None:
        self.team = team
        self.period = period
        self.repeats = repeats
        self.pending: list[_Report] = []
        #: every entry sent, by machine, and the machines MachineReportInfo last listed
        self.history: dict[str, list[ReportEntry]] = {}
        self.listed: set[str] = set()
        #: machines whose entries went out again since the caller last cleared this
        self.resent: list[str] = []

    def add(self, entries: list[ReportEntry]) -> None:
        self.pending.extend(_Report(e) for e in entries)
        for e in entries:
            self.history.setdefault(e.machine, []).append(e)

    def due(self, now: float, acknowledged: set[str]) -> MachineReport_pb2.MachineReport | None:
        """The MachineReport to send now, or None."""
        forgotten = sorted(self.listed - acknowledged)
        self.listed = set(acknowledged)
        waiting = {id(r.entry) for r in self.pending}  # entries still going out: kept as is
        for machine in forgotten:
            again = [e for e in self.history.get(machine, []) if id(e) not in waiting]
            self.pending.extend(_Report(e) for e in again)
            if again:
                self.resent.append(machine)
        self.pending = [
            r
            for r in self.pending
            if not (r.sends >= self.repeats and r.entry.machine in acknowledged)
        ]
        due = [r for r in self.pending if now - r.last_sent >= self.period or now < r.last_sent]
        if not due:
            return None
        merged: dict[str, MachineReport_pb2.MachineReportEntry] = {}
        for r in due:
            r.sends += 1
            r.last_sent = now
            entry = merged.setdefault(
                r.entry.machine, MachineReport_pb2.MachineReportEntry(name=r.entry.machine)
            )
            if r.entry.zone is not None:
                entry.zone = r.entry.zone  # type: ignore[assignment]
            if r.entry.type is not None:
                entry.type = r.entry.type
        msg = MachineReport_pb2.MachineReport(team_color=int(self.team))  # type: ignore[arg-type]
        msg.machines.extend(merged[name] for name in sorted(merged))
        return msg


@dataclass
class PendingPrepare:
    prepare: Prepare
    task_id: int | None
    first_sent: float
    sends: int = 0
    last_sent: float = float("-inf")


@dataclass
class PrepareOutcome:
    pending: PendingPrepare
    state: MachineState | None  # None: given up (the task is over)


@dataclass
class PrepareBook:
    team: Team
    period: float = 1.0
    pending: list[PendingPrepare] = field(default_factory=list)

    def add(self, prepare: Prepare, task_id: int | None, now: float) -> None:
        self.pending = [p for p in self.pending if p.prepare.machine != prepare.machine]
        self.pending.append(PendingPrepare(prepare, task_id, now))

    def due(
        self, now: float, view: RefereeView, live_tasks: set[int]
    ) -> tuple[list[MachineInstructions_pb2.PrepareMachine], list[PrepareOutcome]]:
        send: list[MachineInstructions_pb2.PrepareMachine] = []
        done: list[PrepareOutcome] = []
        keep: list[PendingPrepare] = []
        for p in self.pending:
            machine = view.machines.get(p.prepare.machine)
            if (
                machine is not None
                and machine.seen_at > p.first_sent
                and machine.state in TAKEN_STATES
            ):
                done.append(PrepareOutcome(p, machine.state))
                continue
            if p.task_id is not None and p.task_id not in live_tasks:
                done.append(PrepareOutcome(p, None))
                continue
            keep.append(p)
            never_sent = p.sends == 0
            idle_since_sent = (
                machine is not None
                and machine.seen_at > p.last_sent
                and machine.state is MachineState.IDLE
            )
            if never_sent or (idle_since_sent and now - p.last_sent >= self.period):
                p.sends += 1
                p.last_sent = now
                send.append(prepare_message(self.team, p.prepare))
        self.pending = keep
        return send, done


def prepare_message(team: Team, p: Prepare) -> MachineInstructions_pb2.PrepareMachine:
    msg = MachineInstructions_pb2.PrepareMachine(team_color=int(team), machine=p.machine)  # type: ignore[arg-type]
    if p.bs_side is not None and p.bs_color is not None:
        msg.instruction_bs.side = p.bs_side  # type: ignore[assignment]
        msg.instruction_bs.color = p.bs_color  # type: ignore[assignment]
    elif p.ds_gate is not None:
        msg.instruction_ds.gate = p.ds_gate
    elif p.rs_ring is not None:
        msg.instruction_rs.ring_color = p.rs_ring  # type: ignore[assignment]
    elif p.cs_operation is not None:
        msg.instruction_cs.operation = p.cs_operation  # type: ignore[assignment]
    return msg
