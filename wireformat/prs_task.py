"""The team link's PrsTask enums as Python enums, one definition for the teamserver and the
robot agent (docs/team-link.md). No I/O.

Values equal ``rcll_team`` (``PrsTask.proto``), so ``FailureReason(msg.failureReason)`` works
directly; the enums give the two sides names to compare and log instead of bare numbers.
"""

from __future__ import annotations

import enum


class FailureReason(enum.IntEnum):
    """Why a task failed; values equal ``rcll_team.FailureReason``."""

    FAILURE_UNSPECIFIED = 0
    NAVIGATION_FAILED = 1
    ALIGNMENT_FAILED = 2
    GRIPPER_FAILED = 3
    MACHINE_NOT_FOUND = 4
    LIGHT_NOT_DETECTED = 5
    MACHINE_NOT_READY = 6
    NO_WORKPIECE = 7
    TIMEOUT = 8
    CANCELLED = 9
    REJECTED = 10
