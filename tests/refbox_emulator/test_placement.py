"""Placement (rules-2016.md 2.1) and the emulator's metric machine poses."""

from __future__ import annotations

import math
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import (
    MACHINE_DEPTH,
    MACHINE_NAMES,
    MACHINE_WIDTH,
    Pose2D,
    Team,
    counterpart,
    machine_team,
    mirror_zone,
    zone_bounds,
    zone_center,
    zone_team,
)
from refbox_emulator.placement import (
    PAIRS,
    YAWS_DEG,
    draw_yaws,
    fit_pose,
    fitting_yaws,
    machine_poses,
    place_machines,
)

seeds = st.integers(min_value=0, max_value=2**32 - 1)


@settings(deadline=None)
@given(seeds)
def test_placement_invariants_for_any_seed(seed: int) -> None:
    zones = place_machines(random.Random(seed))
    assert set(zones) == set(MACHINE_NAMES)
    assert len(set(zones.values())) == 12
    assert (zones["C-BS"], zones["C-DS"], zones["M-BS"], zones["M-DS"]) == (9, 4, 21, 16)
    for name in MACHINE_NAMES:
        assert zones[counterpart(name)] == mirror_zone(zones[name])
    for team in Team:
        away = {
            n[2:4]
            for n in MACHINE_NAMES
            if machine_team(n) is team and zone_team(zones[n]) is not team
        }
        assert sorted(away) == ["CS", "RS"]  # exactly one RS and one CS in the other half
        away_names = [
            n for n in MACHINE_NAMES if machine_team(n) is team and zone_team(zones[n]) is not team
        ]
        assert len(away_names) == 2


def test_placement_is_reproducible_and_varies_with_the_seed() -> None:
    assert place_machines(random.Random(7)) == place_machines(random.Random(7))
    fields = {tuple(sorted(place_machines(random.Random(s)).items())) for s in range(30)}
    assert len(fields) > 10


def _serving_spots(pose: Pose2D) -> list[tuple[float, float]]:
    """Where a robot stands to serve the input (local +x) and the output face (local -x)."""
    reach = MACHINE_DEPTH / 2 + 0.55
    return [
        (pose.x + sign * reach * math.cos(pose.yaw), pose.y + sign * reach * math.sin(pose.yaw))
        for sign in (1.0, -1.0)
    ]


def _corners(pose: Pose2D) -> list[tuple[float, float]]:
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return [
        (pose.x + dx * c - dy * s, pose.y + dx * s + dy * c)
        for dx in (MACHINE_DEPTH / 2, -MACHINE_DEPTH / 2)
        for dy in (MACHINE_WIDTH / 2, -MACHINE_WIDTH / 2)
    ]


@settings(deadline=None)
@given(seeds)
def test_poses_leave_room_to_serve_both_faces_and_mirror(seed: int) -> None:
    rng = random.Random(seed)
    zones = place_machines(rng)
    poses = machine_poses(zones, draw_yaws(rng, zones))
    room = 0.23 + 0.13  # robot radius and the margin the robots' planner keeps to an edge
    for name, pose in poses.items():
        x0, x1, y0, y1 = zone_bounds(zones[name])
        for cx, cy in _corners(pose):  # the footprint stays in the zone
            assert x0 - 1e-9 <= cx <= x1 + 1e-9 and y0 - 1e-9 <= cy <= y1 + 1e-9, name
        for sx, sy in _serving_spots(pose):  # a robot fits in front of either face
            assert -6 + room - 1e-9 <= sx <= 6 - room + 1e-9, (name, pose)
            assert room - 1e-9 <= sy <= 6 - room + 1e-9, (name, pose)
        zx, zy = zone_center(zones[name])
        assert abs(pose.x - zx) <= 0.15 + 1e-9 and abs(pose.y - zy) <= 0.15 + 1e-9
        steps = math.degrees(pose.yaw) / 45
        assert abs(steps - round(steps)) < 1e-9
    for pair in PAIRS:
        cyan, magenta = poses[f"C-{pair}"], poses[f"M-{pair}"]
        assert (magenta.x, magenta.y) == (-cyan.x, cyan.y)
        assert math.isclose(math.cos(magenta.yaw), -math.cos(cyan.yaw), abs_tol=1e-9)
        assert math.isclose(math.sin(magenta.yaw), math.sin(cyan.yaw), abs_tol=1e-9)


def test_a_face_never_points_at_the_wall_of_an_edge_zone() -> None:
    assert fitting_yaws(4) == [0.0, 45.0, 135.0, 180.0, 225.0, 315.0]  # far edge: not 90, 270
    assert fitting_yaws(1) == fitting_yaws(4)  # near edge
    assert fitting_yaws(6) == list(YAWS_DEG)  # an inner zone: every yaw, at the centre
    assert fit_pose(6, 90.0) == Pose2D(3.0, 2.25, math.pi / 2)
    assert fit_pose(4, 90.0) is None
    corner = fit_pose(9, 0.0)  # the cyan BS's zone: moved 8.5 cm off the side wall
    assert corner is not None and math.isclose(corner.x, 4.915) and corner.y == 0.75


def test_every_fitting_yaw_is_drawn_and_no_other() -> None:
    cyan = {"C-BS": 9, "C-DS": 4, "C-RS1": 2, "C-RS2": 3, "C-CS1": 6, "C-CS2": 7}
    zones = cyan | {counterpart(n): mirror_zone(z) for n, z in cyan.items()}
    drawn = [draw_yaws(random.Random(seed), zones) for seed in range(200)]
    # the draws that leave a face walled in are drawn again: a subset, but most of them
    assert (
        set(fitting_yaws(4)) >= {d["C-DS"] for d in drawn} and len({d["C-DS"] for d in drawn}) >= 5
    )
    assert {d["C-CS1"] for d in drawn} == set(YAWS_DEG)


def test_a_fixture_yaw_that_does_not_fit_keeps_the_zone_centre() -> None:
    zones = place_machines(random.Random(1))
    poses = machine_poses(zones, {"C-DS": 90.0})  # Z4 at the far wall: 90 does not fit
    assert (poses["C-DS"].x, poses["C-DS"].y) == zone_center(4)


def test_fixture_yaw_is_used_for_cyan_and_mirrored_for_magenta() -> None:
    zones = place_machines(random.Random(1))
    poses = machine_poses(zones, {"C-RS1": 45.0})
    assert math.isclose(math.degrees(poses["C-RS1"].yaw), 45.0)
    assert math.isclose(math.degrees(poses["M-RS1"].yaw), 135.0)
    assert poses["C-BS"].yaw == 0.0
