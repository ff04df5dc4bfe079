"""Gripper actions with their outcome (section 6.3.4).

The thesis's gripper node reports only whether the motor reached its position; the robot
link's ``SimGripperResult`` says more (out of tolerance, nothing there, ...), and a workpiece
may fall. ``GripperAction`` is one pick or place as a skill: it hands out the command to send
(``SimGripperCommand``: seq, action, station point, machine) once, then waits for the result
with that seq and ends SUCCESS (with what the gripper holds) or FAIL with the outcome's name.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

from field_model import StationPoint
from robot_agent.executive import SkillState
from robot_agent.vocabulary import GripAction
from wireformat.gripper import GripOutcome as GripOutcome

RESULT_TIMEOUT = 5.0  # s without a result: the link lost it


@dataclass(frozen=True, slots=True)
class GripCommand:
    """What to send: ``SimGripperCommand`` (action PICK = 1, PLACE = 2)."""

    seq: int
    action: GripAction
    point: StationPoint
    machine: str


@dataclass(frozen=True, slots=True)
class GripResult:
    """What came back: ``SimGripperResult``."""

    seq: int
    outcome: GripOutcome
    workpiece_fell: bool = False
    holding: Hashable = None


class GripperAction:
    """One gripper action and its outcome."""

    def __init__(self, command: GripCommand, now: float, timeout: float = RESULT_TIMEOUT) -> None:
        self.command = command
        self._sent = False
        self._deadline = now + timeout
        self._result: GripResult | None = None

    def command_to_send(self) -> GripCommand | None:
        """The command, the first time it is asked for; None afterwards."""
        if self._sent:
            return None
        self._sent = True
        return self.command

    def on_result(self, result: GripResult) -> None:
        """Feed a gripper result; results of other commands are ignored."""
        if result.seq == self.command.seq:
            self._result = result

    def update(self, now: float) -> SkillState:
        r = self._result
        if r is None:
            if now >= self._deadline:
                return SkillState.fail("no gripper result")
            return SkillState.running()
        if r.outcome is GripOutcome.SUCCEEDED and not r.workpiece_fell:
            return SkillState.success(r.holding)
        reason = r.outcome.name
        if r.workpiece_fell:
            reason += " (the workpiece fell)"
        return SkillState.fail(reason)

    def cancel(self, now: float) -> None:
        """A started gripper motion cannot be taken back; the result is just not awaited."""
