"""The shared field model against rules-2016.md section 1."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from field_model import (
    MACHINE_NAMES,
    MachineType,
    Pose2D,
    Side,
    Team,
    counterpart,
    insertion_area,
    machine_of_tag,
    machine_team,
    machine_type,
    mirror_pose,
    mirror_zone,
    profile,
    start_positions,
    tag_ids,
    zone_bounds,
    zone_center,
    zone_of,
    zone_team,
)

# rules-2016.md section 1.1, the zone table: zone -> (x range, y range)
TABLE = {
    1: ((0, 2), (0, 1.5)), 2: ((0, 2), (1.5, 3)), 3: ((0, 2), (3, 4.5)), 4: ((0, 2), (4.5, 6)),
    5: ((2, 4), (0, 1.5)), 6: ((2, 4), (1.5, 3)), 7: ((2, 4), (3, 4.5)), 8: ((2, 4), (4.5, 6)),
    9: ((4, 6), (0, 1.5)), 10: ((4, 6), (1.5, 3)), 11: ((4, 6), (3, 4.5)), 12: ((4, 6), (4.5, 6)),
}  # fmt: skip


@pytest.mark.parametrize("zone", range(1, 13))
def test_zone_table(zone: int) -> None:
    (x0, x1), (y0, y1) = TABLE[zone]
    assert zone_bounds(zone) == (x0, x1, y0, y1)
    assert zone_bounds(zone + 12) == (-x1, -x0, y0, y1)
    assert zone_center(zone) == ((x0 + x1) / 2, (y0 + y1) / 2)
    assert zone_team(zone) is Team.CYAN and zone_team(zone + 12) is Team.MAGENTA
    assert mirror_zone(zone) == zone + 12 and mirror_zone(zone + 12) == zone


@given(x=st.floats(-6, 6), y=st.floats(0, 6))
def test_zone_of_is_consistent_with_bounds_and_mirroring(x: float, y: float) -> None:
    zone = zone_of(x, y)
    assert zone is not None
    x0, x1, y0, y1 = zone_bounds(zone)
    assert x0 <= x <= x1 and y0 <= y <= y1
    if x != 0:
        assert zone_of(-x, y) == mirror_zone(zone)


def test_points_outside_the_grid_have_no_zone() -> None:
    assert zone_of(4.5, -0.5) is None  # insertion area
    assert zone_of(6.1, 1) is None and zone_of(0, 6.01) is None
    with pytest.raises(ValueError):
        zone_bounds(25)


def test_machines_tags_and_teams() -> None:
    assert len(MACHINE_NAMES) == 12
    assert tag_ids("C-CS1") == (1, 2) and tag_ids("M-DS") == (49, 50)
    assert machine_of_tag(178) == ("C-RS2", Side.OUTPUT)
    assert machine_of_tag(999) is None
    all_tags = [t for name in MACHINE_NAMES for t in tag_ids(name)]
    assert len(set(all_tags)) == 24
    assert machine_team("M-RS1") is Team.MAGENTA and machine_type("M-RS1") is MachineType.RS
    assert counterpart("C-BS") == "M-BS" and counterpart("M-CS2") == "C-CS2"
    with pytest.raises(ValueError):
        machine_team("X-BS")


def test_mirror_pose() -> None:
    p = mirror_pose(Pose2D(1.0, 2.0, math.radians(45)))
    assert (p.x, p.y) == (-1.0, 2.0)
    assert p.yaw == pytest.approx(math.radians(135))
    assert mirror_pose(mirror_pose(Pose2D(3, 4, 0.3))).yaw == pytest.approx(0.3)


def test_insertion_areas_and_start_spots() -> None:
    assert insertion_area(Team.CYAN) == (3.0, 6.0, -1.0, 0.0)
    xs = [p.x for p in start_positions(Team.MAGENTA)]
    assert xs == [-3.5, -4.5, -5.5]
    assert all(p.y == -0.5 for p in start_positions(Team.CYAN))


def test_rules_profile() -> None:
    rules = profile("rcll2016")
    assert (rules.setup_duration, rules.exploration_duration) == (300.0, 240.0)
    assert (rules.production_duration, rules.overtime_end) == (900.0, 1200.0)
    with pytest.raises(ValueError):
        profile("rcll2031")
