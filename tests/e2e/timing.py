"""How far a paced run's machine state times may lie from a lockstep run's, derived from the
clock mode and from the robot's latencies measured in the same run (never a fixed bound).

A transition is *robot-caused* when a robot's message starts it (a prepare, a workpiece put
on an input, one taken from an output): in lockstep the robot acts within the tick it decided
in; paced at ``speed``, its action lands later by ``speed`` times the wall time from the
simulator producing the frame the robot reacted to until the action arrived. Every other
transition follows from an earlier one of the same machine after a duration of the
simulator's or referee box's own (processing, the output cleared, a delivery): those *gaps*
are equal in every clock mode up to one referee-box tick, whatever the machine's load.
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
    """The robot's measured worst reaction, and what it allows in game time."""

    speed: float
    reaction: float  # wall s: the worst action's frame age + frame-to-action time + transport
    actions: int

    @property
    def game_time(self) -> float:
        """How much later than in lockstep a robot-caused transition may come."""
        return self.speed * self.reaction + TICK + STEP

    def __str__(self) -> str:
        return (
            f"{self.actions} robot actions at {self.speed:g}x, worst reaction "
            f"{self.reaction * 1000:.1f} ms wall -> robot-caused times may be up to "
            f"{self.game_time:.3f} s later than in lockstep"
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


def compare_times(
    lockstep: list[Transition], paced: list[Transition], bound: LatencyBound
) -> list[str]:
    """The violations (empty: the paced run's times are what its clock mode allows)."""
    problems = []
    for a, b, gap_a, gap_b in zip(lockstep, paced, gaps(lockstep), gaps(paced), strict=True):
        if a[4] in ROBOT_CAUSED:
            late = b[3] - a[3]
            if not -(TICK + STEP) <= late <= bound.game_time:
                problems.append(f"{b[:3]} robot-caused {late:+.3f} s vs lockstep ({bound})")
        elif abs(gap_b - gap_a) > TICK + 1e-6:
            problems.append(f"{b[:3]} {gap_b:.3f} s after the previous, lockstep {gap_a:.3f} s")
    return problems
