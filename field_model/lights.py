"""The three lamps of a machine's signal tower and their states, one definition for every
process (rules-2016.md sections 4.1 and 5.4).

Values equal ``llsf_msgs.LightColor`` and ``llsf_msgs.LightState``, so that
``LampState(spec.state)`` converts a protobuf field directly.
"""

from __future__ import annotations

import enum


class Lamp(enum.IntEnum):
    """Signal tower lamps; values equal ``llsf_msgs.LightColor``."""

    RED = 0
    YELLOW = 1
    GREEN = 2


class LampState(enum.IntEnum):
    """Values equal ``llsf_msgs.LightState``."""

    OFF = 0
    ON = 1
    BLINK = 2
