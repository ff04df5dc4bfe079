"""Machine placement (rules-2016.md section 2.1) and the emulator's metric machine poses.

The 2016 refbox assigns a zone per machine only. As a documented emulator extension, every
machine also gets a metric pose for the simulator: the zone centre, a yaw that is a multiple
of 45 degrees (drawn per cyan machine), and for each magenta machine the mirror pose of its
cyan namesake (x -> -x, yaw -> 180 deg - yaw; field_model.mirror_pose). Because the zones are
mirrored too, the mirrored pose is the centre of the magenta machine's zone.
"""

from __future__ import annotations

import math
import random

from field_model import Pose2D, Team, counterpart, mirror_pose, mirror_zone, zone_center
from field_model.geometry import normalize_angle

PAIRS: tuple[str, ...] = ("BS", "DS", "RS1", "RS2", "CS1", "CS2")
"""Short machine names; C-X and M-X form the pair X."""

FIXED_CYAN_ZONES: dict[str, int] = {"C-BS": 9, "C-DS": 4}
_SHUFFLE_STEPS = 200
_PLACED_IN_ORDER = ("C-RS1", "C-RS2", "C-CS1", "C-CS2")  # the refbox's fixed internal order


def pair_of(name: str) -> str:
    """The pair (short name) of a machine name: ``C-RS1`` -> ``RS1``."""
    return name[2:]


def machine_name(team: Team, pair: str) -> str:
    """The machine of a team in a pair: (MAGENTA, ``RS1``) -> ``M-RS1``."""
    return f"{team.prefix}-{pair}"


def place_machines(rng: random.Random) -> dict[str, int]:
    """Zones of all 12 machines, generated from scratch as the 2016 refbox does.

    BS and DS are fixed, the four other cyan machines take the first four free zones of a
    shuffled cyan zone list, magenta mirrors cyan, then one RS pair and one CS pair swap sides.
    """
    zones = list(range(1, 13))
    for _ in range(_SHUFFLE_STEPS):
        i, j = rng.randrange(12), rng.randrange(12)
        zones[i], zones[j] = zones[j], zones[i]
    free = [z for z in zones if z not in FIXED_CYAN_ZONES.values()]
    placement = dict(FIXED_CYAN_ZONES)
    for name, zone in zip(_PLACED_IN_ORDER, free, strict=False):
        placement[name] = zone
    for name in list(placement):
        placement[counterpart(name)] = mirror_zone(placement[name])
    for swapped in (rng.choice(("RS1", "RS2")), rng.choice(("CS1", "CS2"))):
        cyan, magenta = machine_name(Team.CYAN, swapped), machine_name(Team.MAGENTA, swapped)
        placement[cyan], placement[magenta] = placement[magenta], placement[cyan]
    return placement


def draw_yaws(rng: random.Random) -> dict[str, float]:
    """A yaw (degrees, multiple of 45) per cyan machine; the magenta ones follow by mirroring."""
    return {machine_name(Team.CYAN, pair): 45.0 * rng.randrange(8) for pair in PAIRS}


def machine_poses(zones: dict[str, int], cyan_yaw_deg: dict[str, float]) -> dict[str, Pose2D]:
    """Metric pose of every machine: zone centre and yaw for cyan, mirror pose for magenta.

    A magenta machine whose zone is not the mirror of its namesake's (possible only with a
    hand-written fixture) still gets its own zone centre, with the mirrored yaw.
    """
    poses: dict[str, Pose2D] = {}
    for pair in PAIRS:
        cyan, magenta = machine_name(Team.CYAN, pair), machine_name(Team.MAGENTA, pair)
        x, y = zone_center(zones[cyan])
        pose = Pose2D(x, y, normalize_angle(math.radians(cyan_yaw_deg.get(cyan, 0.0))))
        poses[cyan] = pose
        mx, my = zone_center(zones[magenta])
        poses[magenta] = Pose2D(mx, my, mirror_pose(pose).yaw)
    return poses
