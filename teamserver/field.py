"""The zone matrix's geometry: zone numbers, mirrored zone, centre, and physical neighbours.

The 2016 field (24 zones, :func:`FieldLayout.rcll2016`) comes from ``field_model``. The layout is
generic in the number of zones so that schedulers can be measured on larger fields
(:func:`FieldLayout.grid`): zones 1..M/2 form the cyan half, M/2+1..M the magenta half, and
mirrored(z_i) = z_{i+M/2} (thesis eq. 3.23).

Neighbours are the von Neumann neighbourhood of range 1 (eq. 3.3-3.5) taken from the actual
geometry: two zones are neighbours when they share an edge, across the centre line too. The
printed edge rule (3.7) links zones that do not touch (Z4-Z5, ...); we do not follow it.
"""

from __future__ import annotations

from dataclasses import dataclass

from field_model import ZONES as RCLL2016_ZONES
from field_model import Team, zone_center


@dataclass(frozen=True, slots=True)
class FieldLayout:
    """Zones of a field: numbers 1..M, centres, neighbours; the mirror is z <-> z +- M/2."""

    zones: tuple[int, ...]
    centres: dict[int, tuple[float, float]]
    neighbours: dict[int, tuple[int, ...]]

    @property
    def half(self) -> int:
        return len(self.zones) // 2

    def mirror(self, zone: int) -> int:
        half = self.half
        return zone + half if zone <= half else zone - half

    def team_of(self, zone: int) -> Team:
        """The team whose half holds the zone."""
        return Team.CYAN if zone <= self.half else Team.MAGENTA

    @staticmethod
    def grid(columns: int, rows: int, width: float = 2.0, height: float = 1.5) -> FieldLayout:
        """A field numbered like the 2016 one: per half, ``columns`` columns from the centre line
        outwards, ``rows`` zones per column bottom up; magenta mirrors cyan."""
        half = columns * rows
        centres: dict[int, tuple[float, float]] = {}
        cell: dict[tuple[int, int], int] = {}  # (signed column, row) -> zone
        for k in range(1, half + 1):
            col, row = (k - 1) // rows, (k - 1) % rows
            x, y = width * (col + 0.5), height * (row + 0.5)
            centres[k], centres[k + half] = (x, y), (-x, y)
            cell[(col + 1, row)] = k
            cell[(-(col + 1), row)] = k + half
        neighbours: dict[int, tuple[int, ...]] = {}
        for (c, r), zone in cell.items():
            around = [(c, r - 1), (c, r + 1), (c + 1, r), (c - 1, r)]
            if c == 1:
                around[3] = (-1, r)  # across the centre line
            elif c == -1:
                around[2] = (1, r)
            neighbours[zone] = tuple(sorted(cell[p] for p in around if p in cell))
        return FieldLayout(tuple(range(1, 2 * half + 1)), centres, neighbours)

    @staticmethod
    def rcll2016() -> FieldLayout:
        """The 2016 field: 24 zones of 2 m x 1.5 m (rules-2016.md section 1.1)."""
        layout = FieldLayout.grid(3, 4)
        assert layout.zones == RCLL2016_ZONES
        for zone in layout.zones:  # the grid's centres are the field model's
            assert layout.centres[zone] == zone_center(zone)
        return layout


RCLL2016_LAYOUT = FieldLayout.rcll2016()
