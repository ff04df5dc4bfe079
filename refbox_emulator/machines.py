"""The production state machine of one MPS (rules-2016.md sections 5.4-5.6).

A machine reacts to prepare instructions from its team (5.5), to MPS events (5.6: from the
simulator, the referee, or the emulator's own machine model) and to production time (timers,
scheduled down periods). It never looks at workpieces. What it wants done outside itself is
written into a :class:`MachineEffects` sink: awards, attention messages, commands to the MPS,
state changes for the game report.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from field_model import MachineState, MachineType, Side, Team
from refbox_emulator import constants as c
from refbox_emulator.lights import (
    BROKEN_LIGHTS,
    GREEN_BLINK,
    GREEN_ON,
    GREEN_YELLOW_ON,
    RED_ON,
    YELLOW_BLINK,
    YELLOW_ON,
    Lights,
)
from refbox_emulator.parameters import DownPeriod
from refbox_emulator.products import BaseColor, RingColor
from refbox_emulator.scoring import Award


class MpsEvent(enum.IntEnum):
    """What an MPS reports; values equal ``llsf_msgs.MachineState`` (IDLE is not an event)."""

    AVAILABLE = 2
    PROCESSED = 3
    DELIVERED = 4
    RETRIEVED = 5
    RESET = 15


class CsOperation(enum.IntEnum):
    """Cap station operation; values equal ``llsf_msgs.CsOp``."""

    RETRIEVE_CAP = 1
    MOUNT_CAP = 2


@dataclass(frozen=True, slots=True)
class BsInstruction:
    """Base station: dispense a base of ``color`` at ``side``."""

    side: Side
    color: BaseColor


@dataclass(frozen=True, slots=True)
class DsInstruction:
    """Delivery station: open ``gate`` (any number; 0 is the wildcard)."""

    gate: int


@dataclass(frozen=True, slots=True)
class RsInstruction:
    """Ring station: mount a ring of ``color``."""

    color: RingColor


@dataclass(frozen=True, slots=True)
class CsInstruction:
    """Cap station: retrieve or mount a cap."""

    operation: CsOperation


Instruction = BsInstruction | DsInstruction | RsInstruction | CsInstruction


# Commands the refbox sends to an MPS; the emulator's machine model carries them out.
@dataclass(frozen=True, slots=True)
class Dispense:
    """Base station: put a base of ``color`` out at ``side``."""

    machine: str
    color: BaseColor
    side: Side


@dataclass(frozen=True, slots=True)
class MountRing:
    """Ring station: mount a ring of ``color`` on the workpiece at the input."""

    machine: str
    color: RingColor


@dataclass(frozen=True, slots=True)
class OperateCap:
    """Cap station: take the cap off, or put the buffered cap on."""

    machine: str
    operation: CsOperation


@dataclass(frozen=True, slots=True)
class DeliverProduct:
    """Delivery station: take the workpiece in through ``gate``."""

    machine: str
    gate: int


@dataclass(frozen=True, slots=True)
class ResetMps:
    """Clear the MPS (entry into IDLE; on BROKEN the referee empties the machine)."""

    machine: str


MpsCommand = Dispense | MountRing | OperateCap | DeliverProduct | ResetMps


@dataclass(frozen=True, slots=True)
class StateChange:
    """One machine state transition, for the game report."""

    machine: str
    game_time: float
    old: MachineState
    new: MachineState
    reason: str = ""


@dataclass(slots=True)
class MachineEffects:
    """Sink for what machine transitions cause outside the machine."""

    awards: list[Award] = field(default_factory=list)
    attentions: list[tuple[Team, str]] = field(default_factory=list)
    commands: list[MpsCommand] = field(default_factory=list)
    changes: list[StateChange] = field(default_factory=list)


_STATE_LIGHTS: dict[MachineState, Lights] = {
    MachineState.IDLE: GREEN_ON,
    MachineState.PREPARED: GREEN_BLINK,
    MachineState.PROCESSING: GREEN_YELLOW_ON,
    MachineState.PROCESSED: GREEN_YELLOW_ON,
    MachineState.READY_AT_OUTPUT: YELLOW_ON,
    MachineState.WAIT_IDLE: YELLOW_BLINK,
    MachineState.BROKEN: BROKEN_LIGHTS,
    MachineState.DOWN: RED_ON,
}


_UNTIMED_STATES = frozenset(
    {
        MachineState.IDLE,
        MachineState.PROCESSING,
        MachineState.PROCESSED,
        MachineState.READY_AT_OUTPUT,
    }
)


class Machine:
    """One MPS in production."""

    def __init__(
        self,
        name: str,
        team: Team,
        mtype: MachineType,
        zone: int,
        ring_colors: tuple[RingColor, ...] = (),
        ring_costs: dict[RingColor, int] | None = None,
        down: DownPeriod | None = None,
    ) -> None:
        self.name = name
        self.team = team
        self.type = mtype
        self.zone = zone
        self.ring_colors = ring_colors
        self._ring_costs = ring_costs or {}
        self.down_period = down
        self.instant_processing = False
        """Simulation mode: a PROCESSING machine is PROCESSED at once (see ARCHITECTURE.md)."""
        self.rerun_entry_after_down = True
        """Faithful quirk 4: leaving DOWN re-runs the restored state's entry actions."""
        self.reset()

    def reset(self) -> None:
        """Back to the state of parameterisation: IDLE, empty, lights unchanged by production."""
        self.state = MachineState.IDLE
        self.since = 0.0
        self.lights: Lights = GREEN_ON
        self.instruction: Instruction | None = None
        self.ds_last_gate: int | None = None
        self.holds_cap = False
        self.bases_added = 0
        self.bases_used = 0
        self.state_before_down: MachineState | None = None
        self._since_before_down = 0.0
        self.deferred: list[MpsEvent] = []
        self.broken_reason = ""

    def state_lights(self) -> Lights:
        """The production signal of the current state (PREPARED blinks for its first 3 s)."""
        return _STATE_LIGHTS[self.state]

    def consume_gate(self) -> int:
        """The gate a delivery report uses: the last processed gate, else the prepared one,
        else 0 (the wildcard, quirk 5); the gate used is cleared."""
        if self.ds_last_gate is not None:
            gate, self.ds_last_gate = self.ds_last_gate, None
            return gate
        if isinstance(self.instruction, DsInstruction):
            gate, self.instruction = self.instruction.gate, None
            return gate
        return 0

    @property
    def loaded(self) -> int:
        """Additional bases on the RS slide not yet used."""
        return self.bases_added - self.bases_used

    # -- inputs ------------------------------------------------------------------------------

    def prepare(self, instruction: Instruction | None, t: float, out: MachineEffects) -> bool:
        """A team's PrepareMachine for an IDLE machine (section 5.5); the instruction is the
        one matching this machine's type, or None. Returns False if ignored (not IDLE)."""
        if self.state is not MachineState.IDLE:
            return False
        problem = self._check_instruction(instruction)
        if problem:
            self._enter(MachineState.BROKEN, t, out, problem)
            return True
        self.instruction = instruction
        self._enter(MachineState.PREPARED, t, out, "prepared")
        if self.type is MachineType.BS:
            self._enter(MachineState.PROCESSING, t, out, "dispense")
        return True

    def break_down(self, reason: str, t: float, out: MachineEffects) -> None:
        """Break the machine (strict prepare mode, or any rule outside the machine)."""
        self._enter(MachineState.BROKEN, t, out, reason)

    def mps_event(self, event: MpsEvent, t: float, out: MachineEffects) -> None:
        """An MPS event in a running production; deferred while the machine is DOWN."""
        if self.state is MachineState.DOWN:
            self.deferred.append(event)
            return
        s = self.state
        if event is MpsEvent.RESET:
            self.instruction = None
            self.ds_last_gate = None
            self.holds_cap = False
            self._enter(MachineState.IDLE, t, out, "reset")
        elif event is MpsEvent.AVAILABLE:
            if s is MachineState.PREPARED:
                self._enter(MachineState.PROCESSING, t, out, "workpiece at input")
            elif s not in (MachineState.PROCESSING, MachineState.BROKEN):
                self._enter(MachineState.BROKEN, t, out, f"{self.name}: input while not prepared")
        elif event is MpsEvent.PROCESSED:
            if s is MachineState.PROCESSING:
                self._finish_processing(t, out)
        elif event is MpsEvent.DELIVERED:
            if s is MachineState.PROCESSED:
                self._enter(MachineState.READY_AT_OUTPUT, t, out, "workpiece at output")
        elif event is MpsEvent.RETRIEVED and s is MachineState.READY_AT_OUTPUT:
            self._enter(MachineState.WAIT_IDLE, t, out, "workpiece retrieved")

    def add_base(self, t: float, out: MachineEffects) -> None:
        """One more base on the RS slide: +2 while at most 3 are loaded, else BROKEN.
        Counted in every state; points are never revoked (quirk 8)."""
        self.bases_added += 1
        if self.loaded > c.RS_MAX_LOADED:
            self._enter(MachineState.BROKEN, t, out, f"{self.name}: too many bases")
        else:
            out.awards.append(
                Award(self.team, c.ADDITIONAL_BASE_POINTS, f"Added additional base to {self.name}")
            )

    def tick(self, t: float, out: MachineEffects) -> None:
        """Production-time rules of a RUNNING tick: down periods, timers, deferred events."""
        period = self.down_period
        if (
            self.state in _UNTIMED_STATES
            and not self.deferred
            and (period is None or t < period.start)
        ):
            return  # nothing can happen on this tick; the common case, kept cheap
        if self.state is MachineState.DOWN:
            if period is None or not period.contains(t):
                self._leave_down(t, out)
        elif period is not None and period.contains(t):
            self.state_before_down, self._since_before_down = self.state, self.since
            self._enter(MachineState.DOWN, t, out, "scheduled down time")
            return
        elapsed = t - self.since
        if self.state is MachineState.PREPARED and elapsed >= c.PREPARED_BLINK_TIME:
            self.lights = GREEN_ON
        elif self.state is MachineState.WAIT_IDLE and elapsed > c.WAIT_IDLE_TIME:
            self._enter(MachineState.IDLE, t, out, "output cleared")
        elif self.state is MachineState.BROKEN and elapsed > c.BROKEN_RECOVERY_TIME:
            self.bases_used = self.bases_added  # loaded bases are voided
            self.holds_cap = False
            self.instruction = None
            self._enter(MachineState.IDLE, t, out, "recovered")
        if self.state is not MachineState.DOWN and self.deferred:
            events, self.deferred = self.deferred, []
            for event in events:
                self.mps_event(event, t, out)

    # -- internals ---------------------------------------------------------------------------

    def _check_instruction(self, instruction: Instruction | None) -> str:
        """Why a prepare breaks this IDLE machine, or '' if it is accepted."""
        n = self.name
        match self.type, instruction:
            case MachineType.BS, BsInstruction():
                return ""
            case MachineType.DS, DsInstruction():
                return ""  # any gate, even 0 or > 3
            case MachineType.RS, RsInstruction(color=color):
                if color in self.ring_colors:
                    return ""
                return f"Prepare for {n}: invalid ring color {color.name}"
            case MachineType.CS, CsInstruction(operation=CsOperation.RETRIEVE_CAP):
                if not self.holds_cap:
                    return ""
                return f"Prepare for {n}: cannot retrieve cap, already holding one"
            case MachineType.CS, CsInstruction(operation=CsOperation.MOUNT_CAP):
                return "" if self.holds_cap else f"Prepare for {n}: cannot mount cap, holding none"
        return f"Prepare for {n} without {self.type.value} instruction"

    def _finish_processing(self, t: float, out: MachineEffects) -> None:
        if self.type is MachineType.DS:
            self._enter(MachineState.IDLE, t, out, "product delivered")
        else:
            self._enter(MachineState.PROCESSED, t, out, "processing finished")

    def _leave_down(self, t: float, out: MachineEffects) -> None:
        restored = self.state_before_down or MachineState.IDLE
        self.state_before_down = None
        if self.rerun_entry_after_down:
            self._enter(restored, t, out, "down time over")
        else:
            old, self.state, self.since = self.state, restored, self._since_before_down
            self.lights = GREEN_ON if restored is MachineState.PREPARED else _STATE_LIGHTS[restored]
            out.changes.append(StateChange(self.name, t, old, restored, "down time over"))

    def _enter(self, state: MachineState, t: float, out: MachineEffects, reason: str) -> None:
        """Switch state and run the entry actions of the new state."""
        out.changes.append(StateChange(self.name, t, self.state, state, reason))
        self.state, self.since = state, t
        self.lights = _STATE_LIGHTS[state]
        if state is MachineState.IDLE:
            self.instruction = None
            out.commands.append(ResetMps(self.name))
        elif state is MachineState.BROKEN:
            self.broken_reason = reason
            out.attentions.append((self.team, reason))
            out.commands.append(ResetMps(self.name))
        elif state is MachineState.PROCESSING:
            self._start_processing(t, out)
        elif state is MachineState.PROCESSED:
            if isinstance(self.instruction, RsInstruction):
                # Runs again if the machine was PROCESSED when it went DOWN (quirk 4).
                self.bases_used += self._ring_costs[self.instruction.color]
            elif isinstance(self.instruction, CsInstruction):
                self.holds_cap = self.instruction.operation is CsOperation.RETRIEVE_CAP

    def _start_processing(self, t: float, out: MachineEffects) -> None:
        instruction = self.instruction
        if isinstance(instruction, BsInstruction):
            out.commands.append(Dispense(self.name, instruction.color, instruction.side))
        elif isinstance(instruction, RsInstruction):
            cost = self._ring_costs[instruction.color]
            if self.loaded < cost:
                reason = f"{self.name}: insufficient bases ({self.loaded} < {cost})"
                self._enter(MachineState.BROKEN, t, out, reason)
                return
            out.commands.append(MountRing(self.name, instruction.color))
        elif isinstance(instruction, CsInstruction):
            out.commands.append(OperateCap(self.name, instruction.operation))
        elif isinstance(instruction, DsInstruction):
            self.ds_last_gate = instruction.gate
            self.instruction = None  # the prepared gate becomes the "last gate"
            out.commands.append(DeliverProduct(self.name, instruction.gate))
        if self.instant_processing:
            self._finish_processing(t, out)
