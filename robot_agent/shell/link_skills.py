"""The skills the low level leaves to the shell (``vocabulary``): reading the light signal,
sending an observation, and the machine preparation the teamserver does. No I/O: each skill
reads what ``AgentCore`` fed it and leaves what to send in the core's send queues
(``to_robot``, ``to_teamserver``, ``to_refbox``).

* ``classify_light(machine)`` streams the camera at ``CAMERA_RATE_HZ`` (5 Hz: the 2 Hz default
  sees a 2 Hz blink at one phase only) while it reads, feeds every image to a
  ``robot_agent.vision.LightReader`` and ends with a ``LightReading`` or FAIL (no tower in view,
  lamps undecided). The camera stops streaming when the last reader ends.
* ``report_observation(machine, zone, light)`` queues a LightObservation and a
  MachineObservation of that machine in that zone (the plan aligned in front of it).
* ``prepare_machine(machine, instruction)``: the teamserver prepares machines itself (PrepareMachine
  to the referee box when it sends the task; docs/team-link.md: "a robot never prepares"), so the
  robot only checks that the prepare took: it waits until the referee box's team MachineInfo
  shows the machine past IDLE (PREPARED, PROCESSING, PROCESSED or READY-AT-OUTPUT).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Protocol

from field_model import MachineState, MachineType, machine_type
from robot_agent.executive import SkillState
from robot_agent.shell.pending_reports import LightReading

if TYPE_CHECKING:
    from robot_agent.vision import LightClassifier, LightReader, LightVerdict

#: how long one reading looks at most (the plan's own timeout is longer)
READ_TIMEOUT = 4.0
READ_MIN_DURATION = 1.2  # the 5 Hz stream covers the 2 Hz blink cycle in this time

#: machine states that show a prepare took: a base station dispenses at once (PREPARED, then
#: PROCESSING ... READY-AT-OUTPUT); every other machine waits PREPARED for the robot's
#: workpiece. A ring, cap or delivery station still PROCESSING another robot's workpiece has
#: ignored the prepare (rules-2016.md 5.5): a robot that took PROCESSING for "prepared" put its
#: product on a busy delivery station, which never took it, and blocked its input for the rest
#: of the game.
PREPARED_STATES = frozenset(
    {
        MachineState.PREPARED.value,
        MachineState.PROCESSING.value,
        MachineState.PROCESSED.value,
        MachineState.READY_AT_OUTPUT.value,
    }
)
WAITING_PREPARED = frozenset({MachineState.PREPARED.value})


def prepared_states(machine: str) -> frozenset[str]:
    """The states that show a prepare of ``machine`` took."""
    return PREPARED_STATES if machine_type(machine) is MachineType.BS else WAITING_PREPARED


class ShellSide(Protocol):
    """What the link skills need of the core."""

    def start_camera(self, reader: LightReader) -> None: ...

    def stop_camera(self, reader: LightReader) -> None: ...

    def classifier(self) -> LightClassifier: ...

    def send_light(self, machine: str, zone: int, light: LightReading) -> None: ...

    def machine_state(self, machine: str) -> str | None: ...


def reading_of(verdict: LightVerdict) -> LightReading | None:
    """The lamps of a decided verdict and a confidence: the pattern's mean probability for a
    steady pattern, else the share of frames that agree with each lamp's state (worst lamp)."""
    from robot_agent.vision import Lamp, LampState

    signal = verdict.signal
    if not signal.decided:
        return None
    states = {lamp: signal.lamps[lamp] or LampState.OFF for lamp in Lamp}
    code = signal.steady_code
    if code is not None:
        confidence = signal.pattern_probabilities[code - 1]
    else:
        agree = []
        for lamp, state in states.items():
            share = signal.lit_share[lamp]
            agree.append(
                1.0 if state is LampState.BLINK else share if state is LampState.ON else 1 - share
            )
        confidence = min(agree)
    return LightReading(
        int(states[Lamp.RED]), int(states[Lamp.YELLOW]), int(states[Lamp.GREEN]),
        round(float(confidence), 4),
    )  # fmt: skip


class LightSkill:
    """``classify_light(machine)``: read the signal tower in front."""

    def __init__(self, shell: ShellSide, now: float) -> None:
        from robot_agent.vision import LightReader

        self._shell = shell
        self.reader = LightReader(
            shell.classifier(), now, timeout=READ_TIMEOUT, min_duration=READ_MIN_DURATION
        )
        shell.start_camera(self.reader)

    def update(self, now: float) -> SkillState:
        from robot_agent.vision import ReadOutcome

        verdict = self.reader.verdict(now)
        if verdict is None:
            return SkillState.running()
        self._shell.stop_camera(self.reader)
        reading = reading_of(verdict) if verdict.outcome is ReadOutcome.DECIDED else None
        if reading is None:
            return SkillState.fail(
                f"light signal {verdict.outcome.value} ({verdict.images} images)"
            )
        return SkillState.success(reading)

    def cancel(self, now: float) -> None:
        self._shell.stop_camera(self.reader)


class Done:
    """A skill that is done when it starts (its work was queuing a message)."""

    def __init__(self, result: Hashable = None) -> None:
        self._result = result

    def update(self, now: float) -> SkillState:
        return SkillState.success(self._result)

    def cancel(self, now: float) -> None:
        return None


class PreparedCheck:
    """``prepare_machine``: wait until the machine shows that the teamserver's prepare took."""

    def __init__(self, machine: str, state_of: Callable[[str], str | None]) -> None:
        self._machine = machine
        self._state_of = state_of

    def update(self, now: float) -> SkillState:
        state = self._state_of(self._machine)
        if state in prepared_states(self._machine):
            return SkillState.success(state)
        if state in (MachineState.BROKEN.value, MachineState.DOWN.value):
            return SkillState.fail(f"{self._machine} is {state}")
        return SkillState.running()  # the plan's timeout ends it

    def cancel(self, now: float) -> None:
        return None


def light_skill(shell: ShellSide) -> Callable[[tuple[Hashable, ...], float], LightSkill]:
    return lambda args, now: LightSkill(shell, now)


def report_skill(shell: ShellSide) -> Callable[[tuple[Hashable, ...], float], Done]:
    def start(args: tuple[Hashable, ...], now: float) -> Done:
        machine, zone, light = args
        if not isinstance(light, LightReading) or not isinstance(zone, int):
            raise ValueError(f"report_observation wants (machine, zone, LightReading): {args!r}")
        shell.send_light(str(machine), zone, light)
        return Done()

    return start


def prepare_skill(shell: ShellSide) -> Callable[[tuple[Hashable, ...], float], PreparedCheck]:
    return lambda args, now: PreparedCheck(str(args[0]), shell.machine_state)
