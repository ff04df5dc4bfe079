"""Zone of a point (section 6.3.8): the discretisation of the field into the 24 zones.

The zone grid and its boundary convention live in ``field_model`` (a point on a boundary
belongs to the zone above/right of it in the cyan half and to the mirror-consistent zone in
the magenta half); this module adds the way-point view of the thesis's action server: a name
in, the zone's name out, ``""`` when the point is off the zone grid or the way-point unknown.
"""

from __future__ import annotations

from field_model import Pose2D, zone_of


def zone_of_point(x: float, y: float) -> int | None:
    """The zone containing a field-frame point, or None outside the 24 zones (e.g. in an
    insertion area)."""
    return zone_of(x, y)


def zone_of_pose(pose: Pose2D | None) -> int | None:
    """The zone of a pose's position; None for no pose."""
    return None if pose is None else zone_of(pose.x, pose.y)


def zone_name(zone: int | None) -> str:
    """``Z10``, or ``""`` for no zone (what the thesis's action returns then)."""
    return "" if zone is None else f"Z{zone}"
