"""Placement (rules-2016.md 2.1) and the emulator's metric machine poses."""

from __future__ import annotations

import math
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import (
    MACHINE_NAMES,
    Team,
    counterpart,
    machine_team,
    mirror_zone,
    zone_of,
    zone_team,
)
from refbox_emulator.placement import PAIRS, draw_yaws, machine_poses, place_machines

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


@settings(deadline=None)
@given(seeds)
def test_poses_are_zone_centres_with_45_degree_yaw_mirrored(seed: int) -> None:
    rng = random.Random(seed)
    zones = place_machines(rng)
    poses = machine_poses(zones, draw_yaws(rng))
    for name, pose in poses.items():
        assert zone_of(pose.x, pose.y) == zones[name]
        steps = math.degrees(pose.yaw) / 45
        assert abs(steps - round(steps)) < 1e-9
    for pair in PAIRS:
        cyan, magenta = poses[f"C-{pair}"], poses[f"M-{pair}"]
        assert (magenta.x, magenta.y) == (-cyan.x, cyan.y)
        assert math.isclose(math.cos(magenta.yaw), -math.cos(cyan.yaw), abs_tol=1e-9)
        assert math.isclose(math.sin(magenta.yaw), math.sin(cyan.yaw), abs_tol=1e-9)


def test_fixture_yaw_is_used_for_cyan_and_mirrored_for_magenta() -> None:
    zones = place_machines(random.Random(1))
    poses = machine_poses(zones, {"C-RS1": 45.0})
    assert math.isclose(math.degrees(poses["C-RS1"].yaw), 45.0)
    assert math.isclose(math.degrees(poses["M-RS1"].yaw), 135.0)
    assert poses["C-BS"].yaw == 0.0
