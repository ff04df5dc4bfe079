"""Product colours and workpiece compositions (rules-2016.md sections 5.1, 5.2 and 5.7).

Enum values equal the ``llsf_msgs`` enums (``BaseColor``, ``RingColor``, ``CapColor``,
``Order.Complexity``) so that a protobuf field converts with ``RingColor(msg.ring_color)``.
``BaseColor.CLEAR`` exists only in the emulator's workpiece model: it is the decapped base a
cap station leaves at its output and never appears on the wire.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class BaseColor(enum.IntEnum):
    """Colour of a workpiece base."""

    RED = 1
    BLACK = 2
    SILVER = 3
    CLEAR = 100  # emulator-only: the transparent base of a cap-station shelf workpiece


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


class Complexity(enum.IntEnum):
    """Product complexity: Ck has k rings."""

    C0 = 0
    C1 = 1
    C2 = 2
    C3 = 3


@dataclass(frozen=True, slots=True)
class Product:
    """What a delivery is judged by: base, rings bottom to top, cap."""

    base: BaseColor
    rings: tuple[RingColor, ...]
    cap: CapColor

    @property
    def complexity(self) -> Complexity:
        """Ck: the number of rings."""
        return Complexity(len(self.rings))

    def describe(self) -> str:
        """Short human-readable form, e.g. ``SILVER|BLUE,YELLOW|BLACK``."""
        rings = ",".join(r.name for r in self.rings) or "-"
        return f"{self.base.name}|{rings}|{self.cap.name}"


@dataclass(slots=True)
class Workpiece:
    """A physical workpiece in the emulator's machine model: its composition so far."""

    base: BaseColor
    rings: list[RingColor]
    cap: CapColor | None = None

    def as_product(self) -> Product | None:
        """The product this workpiece represents at a delivery station, or None if it has no
        cap or a clear base (such a piece matches no order)."""
        if self.cap is None or self.base is BaseColor.CLEAR:
            return None
        return Product(self.base, tuple(self.rings), self.cap)
