"""PrepareMachine instructions in the teamserver's terms, and when one has taken effect."""

from __future__ import annotations

from dataclasses import dataclass

from field_model import MachineState


class CsOperation:
    """Values equal ``llsf_msgs.CsOp``."""

    RETRIEVE_CAP = 1
    MOUNT_CAP = 2


@dataclass(frozen=True, slots=True)
class Prepare:
    """One PrepareMachine: exactly one instruction is set, matching the machine's type."""

    machine: str
    bs_side: int | None = None  # llsf_msgs.MachineSide
    bs_color: int | None = None  # llsf_msgs.BaseColor
    ds_gate: int | None = None
    rs_ring: int | None = None  # llsf_msgs.RingColor
    cs_operation: int | None = None  # CsOperation

    def describe(self) -> str:
        if self.bs_side is not None:
            return f"{self.machine} side {self.bs_side} base {self.bs_color}"
        if self.ds_gate is not None:
            return f"{self.machine} gate {self.ds_gate}"
        if self.rs_ring is not None:
            return f"{self.machine} ring {self.rs_ring}"
        return f"{self.machine} cs-op {self.cs_operation}"


#: States in which a machine is busy with (or broken by) what it was prepared for.
TAKEN_STATES = frozenset(
    {
        MachineState.PREPARED,
        MachineState.PROCESSING,
        MachineState.PROCESSED,
        MachineState.READY_AT_OUTPUT,
        MachineState.WAIT_IDLE,
        MachineState.BROKEN,
    }
)
#: States in which a machine can do nothing for us now.
UNAVAILABLE_STATES = frozenset({MachineState.BROKEN, MachineState.DOWN})


def parse_state(text: str) -> MachineState | None:
    """The state of a MachineInfo state string ('' outside production: None)."""
    try:
        return MachineState(text)
    except ValueError:
        return None
