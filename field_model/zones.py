"""Zones of the 2016 field (rules-2016.md section 1.1): 24 zones of 2 m x 1.5 m.

Frame: origin at the middle of one long edge, x to the right, y into the field; the field spans
x in [-6, 6], y in [0, 6]. Z1..Z12 lie in the cyan half (x > 0), Z13..Z24 are their mirror images.
"""

from __future__ import annotations

from field_model.geometry import Pose2D
from field_model.teams import Team

FIELD_X = (-6.0, 6.0)
FIELD_Y = (0.0, 6.0)
ZONE_WIDTH = 2.0
ZONE_HEIGHT = 1.5
ZONES: tuple[int, ...] = tuple(range(1, 25))
_ROWS = 4


def _check(zone: int) -> None:
    if zone not in ZONES:
        raise ValueError(f"no zone Z{zone}; zones are Z1..Z24")


def zone_team(zone: int) -> Team:
    """The team whose half holds the zone."""
    _check(zone)
    return Team.CYAN if zone <= 12 else Team.MAGENTA


def mirror_zone(zone: int) -> int:
    """Zk <-> Z(k+12)."""
    _check(zone)
    return zone + 12 if zone <= 12 else zone - 12


def zone_bounds(zone: int) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of a zone."""
    _check(zone)
    k = zone if zone <= 12 else zone - 12
    col, row = (k - 1) // _ROWS, (k - 1) % _ROWS
    x0, x1 = ZONE_WIDTH * col, ZONE_WIDTH * (col + 1)
    y0, y1 = ZONE_HEIGHT * row, ZONE_HEIGHT * (row + 1)
    if zone > 12:
        x0, x1 = -x1, 0.0 - x0 + 0.0  # + 0.0 turns -0.0 into 0.0
    return x0, x1, y0, y1


def zone_center(zone: int) -> tuple[float, float]:
    x0, x1, y0, y1 = zone_bounds(zone)
    return (x0 + x1) / 2, (y0 + y1) / 2


def zone_of(x: float, y: float) -> int | None:
    """The zone containing a point, or None outside the zone grid.

    Points on a boundary belong to the zone above/right of it in the cyan half and to the
    mirror-consistent zone in the magenta half, so zone_of(mirror(p)) == mirror(zone_of(p)).
    """
    if not (FIELD_X[0] <= x <= FIELD_X[1] and FIELD_Y[0] <= y <= FIELD_Y[1]):
        return None
    ax = abs(x)
    col = min(int(ax // ZONE_WIDTH), 2)
    row = min(int(y // ZONE_HEIGHT), _ROWS - 1)
    k = col * _ROWS + row + 1
    return k if x >= 0 else k + 12


def in_field(x: float, y: float, margin: float = 0.0) -> bool:
    """Whether (x, y) lies on the field grown by ``margin`` metres on every side (False for a
    NaN or infinite coordinate)."""
    return (
        FIELD_X[0] - margin <= x <= FIELD_X[1] + margin
        and FIELD_Y[0] - margin <= y <= FIELD_Y[1] + margin
    )


def insertion_area(team: Team) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of a team's insertion area, below y = 0."""
    return (3.0, 6.0, -1.0, 0.0) if team is Team.CYAN else (-6.0, -3.0, -1.0, 0.0)


def start_positions(team: Team) -> tuple[Pose2D, Pose2D, Pose2D]:
    """The three robot start spots of a team in its insertion area, facing into the field."""
    sign = 1.0 if team is Team.CYAN else -1.0
    return tuple(Pose2D(sign * x, -0.5, 1.5707963267948966) for x in (3.5, 4.5, 5.5))  # type: ignore[return-value]
