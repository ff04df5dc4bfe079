"""Retries and timeouts of the plan library, in simulated seconds.

The thesis gives ten retries for way-point movement (figures 6.7 and 6.8) and the 60 s wait of
its timeout idiom (section 5.3.2.2); every other figure here is ours, chosen from the 2016
machine processing times (BS 3-5 s, CS 15-25 s, RS 40-60 s, DS 20-40 s) with a margin.
"""

from __future__ import annotations

from field_model import MachineType

WAYPOINT_RETRIES = 10
MOVE_ATTEMPT_TIMEOUT = 60.0  # one way-point movement; the thesis's wait-timeout example
MOVE_TIMEOUTS = 2  # attempts that ran out of time before a move gives up
RETRY_PAUSE = 1.0  # between two movement attempts, so that a blocking robot can pass
LOOK_AROUND_TIMEOUT = 20.0
BELIEF_WAITS = 3  # pauses for the team's belief of a machine no one has measured
ALIGN_TIMEOUT = 20.0  # each alignment stage
GRIP_TIMEOUT = 10.0
GRIP_ATTEMPTS = 2  # a grip out of tolerance is re-aligned and tried once more
PREPARE_TIMEOUT = 5.0
LIGHT_TIMEOUT = 10.0
REPORT_TIMEOUT = 5.0

#: How long a plan waits for a machine to put its product at the output.
READY_TIMEOUT: dict[MachineType, float] = {
    MachineType.BS: 30.0,
    MachineType.CS: 60.0,
    MachineType.RS: 120.0,
    MachineType.DS: 60.0,
}
