"""Rule constants of the 2016 refbox (tag 2016-1) that are not phase durations; those live in
``field_model.RulesProfile``. Section numbers refer to rules-2016.md."""

from __future__ import annotations

TICK = 0.04
"""The refbox timer period in seconds (section 3.2); every rule is evaluated per tick."""

# 5.4-5.6 machines
PREPARED_BLINK_TIME = 3.0
WAIT_IDLE_TIME = 5.0  # WAIT-IDLE -> IDLE after more than this
BROKEN_RECOVERY_TIME = 30.0  # BROKEN -> IDLE after more than this
RS_MAX_LOADED = 3
ADDITIONAL_BASE_POINTS = 2

# 5.8 delivery
DELIVERY_POINTS = 20
CAP_POINTS = 10
RING_POINTS_BY_COST: dict[int, int] = {0: 5, 1: 10, 2: 20}
PRE_CAP_POINTS_BY_RINGS: dict[int, int] = {1: 10, 2: 30, 3: 80}
WRONG_DELIVERY_POINTS = 1  # wrong gate or too many
LATE_FULL_WINDOW = 10.0  # lateness below this scores 20 - 1.5 * floor(L)
LATE_POINTS_AFTER_WINDOW = 5
BY_ID_RING_POINTS_PER_COST = 2  # SetOrderDelivered path

# 6 robots
MAINTENANCE_ALLOWED_CYCLES = 1
MAINTENANCE_TIME = 120.0
MAINTENANCE_GRACE = 15.0
MAINTENANCE_WARNING = 105.0
BEACON_CLOCK_OFFSET_WARNING = 3.0

# 3.2 game flow
SETUP_WARNING_TIME = 270.0
