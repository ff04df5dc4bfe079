"""The gripper's result on the robot link (``rcll_sim.SimGripperResult.Outcome``) as a Python
enum, one definition for the simulator that reports it and the agent that reads it. No I/O."""

from __future__ import annotations

import enum


class GripOutcome(enum.IntEnum):
    """Values equal ``rcll_sim.SimGripperResult.Outcome``."""

    SUCCEEDED = 1
    OUT_OF_TOLERANCE = 2
    NOTHING_THERE = 3
    POINT_OCCUPIED = 4
    ALREADY_HOLDING = 5
    NOT_HOLDING = 6
    NO_SUCH_POINT = 7
    BUSY = 8
