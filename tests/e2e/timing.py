"""How far a paced run's machine state times may lie from a lockstep run's: bounds derived from
the clock mode, never a fixed tick.

A transition is *robot-caused* when a robot's message starts it (a prepare, a workpiece put
on an input, one taken from an output): in lockstep the robot acts one physics step after the
frame it reacted to; paced with a robot lead bound of L steps (``--robot-lead-steps``), the
world runs at most L steps past a frame before the robot has acted on it, so the action lands
at most L + 2 steps (and one referee-box tick, the refbox's own lead) later than in lockstep,
however loaded the machine. Every other transition follows from an earlier one of the same
machine after a duration of the simulator's or referee box's own (processing, the output
cleared, a delivery): those *gaps* are equal in every clock mode up to one referee-box tick.

The robot's measured reaction (frame age plus frame-to-action time, wall seconds) is printed
beside: ``speed`` times it is what a run without the lead bound would lose.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

from examples.robot_client import ReactionTiming

TICK = 0.04  # the emulator's tick
STEP = 1 / 60  # the simulator's physics step
ROBOT_CAUSED = {"prepared", "workpiece at input", "workpiece retrieved"}
#: Window (wall seconds) over which a frame's least delay is taken as the link's base delay.
AGE_WINDOW = 2.0
#: Wall seconds after an action whose frames' ages bound the action's own transport.
TRANSPORT_WINDOW = 0.25

Transition = tuple[str, str, str, float, str]  # machine, from, to, game time, reason


def transitions(report: dict[str, Any]) -> list[Transition]:
    return [
        (h["machine"], h["from"], h["to"], h["game_time"], h["reason"])
        for h in report["machine_history"]
    ]


def frame_ages(timing: ReactionTiming, speed: float) -> list[float]:
    """Per sensor frame, how much later (wall s) than the least-delayed frame of the last
    ``AGE_WINDOW`` seconds it arrived for its simulator time: the link's and the simulator's
    momentary lag, which a paced run turns into game time."""
    ages: list[float] = []
    window: deque[tuple[float, float]] = deque()  # (arrival, lateness), lateness increasing
    for sim_time, arrival in timing.frames:
        lateness = arrival - sim_time / speed
        while window and window[0][0] < arrival - AGE_WINDOW:
            window.popleft()
        while window and window[-1][1] >= lateness:
            window.pop()
        window.append((arrival, lateness))
        ages.append(lateness - window[0][1])
    return ages


@dataclass(frozen=True)
class LatencyBound:
    """The robot's measured worst reaction, and what it would cost in game time."""

    speed: float
    reaction: float  # wall s: the worst action's frame age + frame-to-action time + transport
    actions: int

    @property
    def game_time(self) -> float:
        """What the worst reaction would cost in game time without a robot lead bound."""
        return self.speed * self.reaction

    def __str__(self) -> str:
        return (
            f"{self.actions} robot actions at {self.speed:g}x, worst reaction "
            f"{self.reaction * 1000:.1f} ms wall ({self.game_time:.3f} s of game time "
            f"without a lead bound)"
        )


def latency_bound(timing: ReactionTiming, speed: float) -> LatencyBound:
    """Per action: how late the frame it reacted to was, the robot's own time from that frame
    to the action, and, for the action's way to the referee box or simulator, the worst frame
    age in the ``TRANSPORT_WINDOW`` after it (the same links, the same processes)."""
    ages = frame_ages(timing, speed)
    index = {sim_time: i for i, (sim_time, _a) in enumerate(timing.frames)}
    worst = 0.0
    for _what, sim_time, latency in timing.actions:
        i = index[sim_time]
        sent = timing.frames[i][1] + latency
        after = [
            ages[j] for j in range(i, len(ages)) if timing.frames[j][1] <= sent + TRANSPORT_WINDOW
        ]
        worst = max(worst, ages[i] + latency + max(after))
    return LatencyBound(speed, worst, len(timing.actions))


def gaps(history: list[Transition]) -> list[float]:
    """Per transition, game seconds since the machine's previous transition (the first: 0)."""
    last: dict[str, float] = {}
    out = []
    for machine, _f, _t, time, _r in history:
        out.append(time - last.get(machine, time))
        last[machine] = time
    return out


def allowed_lateness(lead_steps: int) -> float:
    """Game seconds a robot-caused transition may come later than in lockstep, paced with a
    robot lead bound of ``lead_steps`` (see the module docstring)."""
    return (lead_steps + 2) * STEP + TICK


def compare_times(
    lockstep: list[Transition], paced: list[Transition], lead_steps: int
) -> list[str]:
    """The violations (empty: the paced run's times are what its clock mode allows)."""
    problems = []
    latest = allowed_lateness(lead_steps)
    for a, b, gap_a, gap_b in zip(lockstep, paced, gaps(lockstep), gaps(paced), strict=True):
        if a[4] in ROBOT_CAUSED:
            late = b[3] - a[3]
            if not -(TICK + STEP) <= late <= latest:
                problems.append(f"{b[:3]} robot-caused {late:+.3f} s vs lockstep (<= {latest:.3f})")
        elif abs(gap_b - gap_a) > TICK + 1e-6:
            problems.append(f"{b[:3]} {gap_b:.3f} s after the previous, lockstep {gap_a:.3f} s")
    return problems
