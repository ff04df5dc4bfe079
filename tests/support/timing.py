"""How far a paced run's machine state times may lie from a lockstep run's: bounds derived from
the clock mode, never a fixed tick.

A transition is *robot-caused* when a robot's message starts it (a prepare, a workpiece put
on an input, one taken from an output): in lockstep the robot acts one physics step after the
frame it reacted to; paced with a robot lead bound of L steps (``--robot-lead-steps``), the
world runs at most L steps past a frame before the robot has acted on it, so the action lands
at most L + 2 steps (and one referee-box tick, the refbox's own lead) later than in lockstep,
however loaded the machine. It may also come *earlier*: the referee box stamps a robot's
message with its own clock, the simulator's last SimTimeSync it has read, and a paced simulator
does not wait for the referee box; a refbox whose process waited d wall seconds for a core reads
the robot's datagram before the syncs the simulator sent meanwhile, so the stamp can be up to
speed x d game seconds old. The emulator measures d in the same run (its report's
``loop_lag.bound``: the worst lateness of its loop); the check takes it from there.

Every other transition follows from an earlier one of the same machine after a duration of the
simulator's or referee box's own (processing, the output cleared, a delivery): those *gaps* are
equal in every clock mode up to one referee-box tick (the referee box times them from the
transition before, so a robot-caused transition's error does not add to the gap after it).
"""

from __future__ import annotations

from typing import Any

TICK = 0.04  # the emulator's tick
STEP = 1 / 60  # the simulator's physics step
ROBOT_CAUSED = {"prepared", "workpiece at input", "workpiece retrieved"}

Transition = tuple[str, str, str, float, str]  # machine, from, to, game time, reason


def transitions(report: dict[str, Any]) -> list[Transition]:
    return [
        (h["machine"], h["from"], h["to"], h["game_time"], h["reason"])
        for h in report["machine_history"]
    ]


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


def allowed_earliness(refbox_lag: float) -> float:
    """Game seconds a robot-caused transition may come earlier than in lockstep, when the
    referee box's clock lagged the simulator's by at most ``refbox_lag`` game seconds."""
    return TICK + STEP + refbox_lag


def compare_times(
    lockstep: list[Transition], paced: list[Transition], lead_steps: int, refbox_lag: float = 0.0
) -> list[str]:
    """The violations (empty: the paced run's times are what its clock mode allows).
    ``refbox_lag``: game seconds the paced run's referee box may have lagged the simulator
    (speed x its measured loop lag)."""
    problems = []
    latest, earliest = allowed_lateness(lead_steps), allowed_earliness(refbox_lag)
    for a, b, gap_a, gap_b in zip(lockstep, paced, gaps(lockstep), gaps(paced), strict=True):
        if a[4] in ROBOT_CAUSED:
            late = b[3] - a[3]
            if not -earliest <= late <= latest:
                problems.append(
                    f"{b[:3]} robot-caused {late:+.3f} s vs lockstep "
                    f"(-{earliest:.3f} .. +{latest:.3f})"
                )
        elif abs(gap_b - gap_a) > TICK + 1e-6:
            problems.append(f"{b[:3]} {gap_b:.3f} s after the previous, lockstep {gap_a:.3f} s")
    return problems
