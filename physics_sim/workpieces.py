"""Workpieces as real products are stacked: a base, up to three rings, maybe a cap.

Colours are the shared :mod:`field_model.products` enums (values equal the referee box's), so a
composition converts to a delivery report without a table. CLEAR is the transparent carrier base
of the cap station's shelf; the 2016 referee box has no value for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from field_model.products import BaseColor, CapColor, RingColor

__all__ = [
    "MAX_RINGS",
    "BaseColor",
    "CapColor",
    "RingColor",
    "Workpiece",
    "WorkpieceError",
    "WorkpieceFactory",
]

MAX_RINGS = 3


class WorkpieceError(ValueError):
    """A processing step that the physical product does not allow (a fourth ring, ...)."""


@dataclass(slots=True)
class Workpiece:
    """One physical product; ``rings`` run bottom to top. Ids are unique within a world."""

    id: int
    base: BaseColor
    rings: list[RingColor] = field(default_factory=list)
    cap: CapColor | None = None

    def mount_ring(self, color: RingColor) -> None:
        """Put a ring on top; a capped product or one with three rings cannot take one."""
        if self.cap is not None:
            raise WorkpieceError(f"workpiece {self.id} has a cap; no ring can be mounted")
        if len(self.rings) >= MAX_RINGS:
            raise WorkpieceError(f"workpiece {self.id} already carries {MAX_RINGS} rings")
        self.rings.append(color)

    def mount_cap(self, color: CapColor) -> None:
        if self.cap is not None:
            raise WorkpieceError(f"workpiece {self.id} already has a cap")
        self.cap = color

    def remove_cap(self) -> CapColor | None:
        """Take the cap off (cap station's retrieve); returns it, or None if there was none."""
        cap, self.cap = self.cap, None
        return cap

    def describe(self) -> str:
        rings = "+".join(r.name for r in self.rings) or "-"
        cap = self.cap.name if self.cap is not None else "-"
        return f"#{self.id} {self.base.name}/{rings}/{cap}"


class WorkpieceFactory:
    """Hands out workpieces with world-unique, deterministic ids."""

    def __init__(self) -> None:
        self._next_id = 1

    def make(
        self, base: BaseColor, rings: list[RingColor] | None = None, cap: CapColor | None = None
    ) -> Workpiece:
        wp = Workpiece(self._next_id, base, list(rings or []), cap)
        self._next_id += 1
        return wp
