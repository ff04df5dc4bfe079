"""Products and workpiece compositions (rules-2016.md sections 5.1, 5.2 and 5.7).

The colours and complexities are the shared ones of :mod:`field_model.products`; ``CLEAR``
appears only in the emulator's workpiece model (the decapped base a cap station leaves at its
output) and never on the wire.
"""

from __future__ import annotations

from dataclasses import dataclass

from field_model.products import ORDER_BASE_COLORS, BaseColor, CapColor, Complexity, RingColor

__all__ = [
    "ORDER_BASE_COLORS",
    "BaseColor",
    "CapColor",
    "Complexity",
    "Product",
    "RingColor",
    "Workpiece",
]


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
