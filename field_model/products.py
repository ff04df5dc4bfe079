"""Product colours and complexities, one definition for every process.

Values equal the ``llsf_msgs`` enums (``BaseColor``, ``RingColor``, ``CapColor``,
``Order.Complexity``), so that a protobuf field converts with ``RingColor(msg.ring_color)``.
``BaseColor.CLEAR`` is the transparent base of a cap station's shelf workpieces: it has no
llsf_msgs value (the 2016 referee box never sees it) and equals ``rcll_sim.SIM_BASE_CLEAR``.
"""

from __future__ import annotations

import enum


class BaseColor(enum.IntEnum):
    """Colour of a workpiece base."""

    RED = 1
    BLACK = 2
    SILVER = 3
    CLEAR = 4


#: The base colours an order can ask for.
ORDER_BASE_COLORS: tuple[BaseColor, ...] = (BaseColor.RED, BaseColor.BLACK, BaseColor.SILVER)


class RingColor(enum.IntEnum):
    """Colour of a ring mounted by a ring station."""

    BLUE = 1
    GREEN = 2
    ORANGE = 3
    YELLOW = 4


class CapColor(enum.IntEnum):
    """Colour of a cap mounted by a cap station."""

    BLACK = 1
    GREY = 2


#: The cap colour on each cap station's shelf, by the station's short name (the 2016
#: simulation's convention: CS1 GREY, CS2 BLACK); the simulator fills the shelves so and the
#: teamserver plans with it.
SHELF_CAP_COLORS: dict[str, CapColor] = {"CS1": CapColor.GREY, "CS2": CapColor.BLACK}


class Complexity(enum.IntEnum):
    """Product complexity: Ck has k rings."""

    C0 = 0
    C1 = 1
    C2 = 2
    C3 = 3
